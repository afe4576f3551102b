//! Meshes made loadable for MuJoCo: a binary STL within MuJoCo's face limit is used as it
//! is; COLLADA, OBJ, ASCII STL and larger STLs are read by `mesh-loader` and written as
//! MuJoCo `.msh` files, one per material, into a cache keyed by the source file's content.
//!
//! A cache entry is the `.msh` parts and a manifest naming them and their colours, written
//! last: each file is written to a temporary file and renamed, so that a reader sees a whole
//! entry or none, and two processes converting the same mesh write the same bytes.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::RobotError;

/// The most triangles a mesh may have: 2 000 000, ten times the largest mesh of the published
/// robots imitgym was tried on (a mobile base's 200 234-face STL) and about 100 MB of vertices
/// once loaded. Larger meshes are refused rather than read (`a_mesh_of_too_many_triangles_is_an_error`).
pub const MAX_MESH_TRIANGLES: usize = 2_000_000;

/// The most faces MuJoCo 3.17 reads from a binary STL ("number of faces should be between 1
/// and 200000"); a larger one is converted.
const MUJOCO_STL_MAX_FACES: usize = 200_000;

/// The version of the conversion, part of the key: entries of another are never read. Raised
/// whenever the output changes for the same input: this code, or the mesh-loader it reads
/// with (2: mesh-loader's COLLADA transforms composed parent after child).
const CONVERTER_VERSION: u32 = 2;

/// A piece of a mesh as MuJoCo loads it.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshPart {
    /// The file MuJoCo loads (the source itself, or a converted `.msh`).
    pub path: PathBuf,
    /// The colour of the part's material in the source file, if it has one.
    pub rgba: Option<[f64; 4]>,
}

/// What a mesh file becomes.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Prepared {
    /// Parts MuJoCo loads, and the source's triangle count.
    Parts(Vec<MeshPart>, usize),
    /// A mesh without a triangle (some published STLs are).
    Empty,
    /// A format imitgym does not read (neither STL, OBJ, COLLADA nor MuJoCo's MSH).
    Unsupported,
}

fn lower_extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

/// The triangle count of a well-formed binary STL, read from its header (84 bytes and 50 a
/// triangle), or `None` when the file is not one (ASCII, truncated).
fn binary_stl_triangles(path: &Path) -> std::io::Result<Option<usize>> {
    use std::io::Read;
    let mut f = std::fs::File::open(path)?;
    let len = f.metadata()?.len();
    let mut head = [0u8; 84];
    if len < 84 || f.read_exact(&mut head).is_err() {
        return Ok(None);
    }
    let n = u32::from_le_bytes([head[80], head[81], head[82], head[83]]) as u64;
    Ok((len == 84 + 50 * n).then_some(n as usize))
}

/// Makes the mesh file `source` (of `link`'s `uri`) loadable, converting it into `cache` when
/// MuJoCo cannot load it as it is.
pub(crate) fn prepare(
    link: &str,
    uri: &str,
    source: &Path,
    cache: &Path,
) -> Result<Prepared, RobotError> {
    let io = |e: std::io::Error| RobotError::Io {
        path: source.to_path_buf(),
        reason: e.to_string(),
    };
    let too_large = |triangles: usize| RobotError::MeshTooLarge {
        link: link.into(),
        uri: uri.into(),
        triangles,
        max: MAX_MESH_TRIANGLES,
    };
    let ext = lower_extension(source);
    if ext == "msh" {
        return Ok(Prepared::Parts(
            vec![MeshPart {
                path: source.to_path_buf(),
                rgba: None,
            }],
            0,
        ));
    }
    if !matches!(ext.as_str(), "stl" | "obj" | "dae") {
        return Ok(Prepared::Unsupported);
    }
    if ext == "stl"
        && let Some(n) = binary_stl_triangles(source).map_err(io)?
    {
        return match n {
            0 => Ok(Prepared::Empty),
            n if n > MAX_MESH_TRIANGLES => Err(too_large(n)),
            n if n <= MUJOCO_STL_MAX_FACES => Ok(Prepared::Parts(
                vec![MeshPart {
                    path: source.to_path_buf(),
                    rgba: None,
                }],
                n,
            )),
            _ => convert(link, uri, source, cache, &ext),
        };
    }
    convert(link, uri, source, cache, &ext)
}

/// The manifest of an entry: `triangles N`, then a line a part, `FILE` or `FILE r g b a`.
fn read_manifest(dir: &Path, manifest: &Path) -> Option<(Vec<MeshPart>, usize)> {
    let text = std::fs::read_to_string(manifest).ok()?;
    let mut lines = text.lines();
    let triangles = lines.next()?.strip_prefix("triangles ")?.parse().ok()?;
    let mut parts = Vec::new();
    for line in lines {
        let mut words = line.split(' ');
        let path = dir.join(words.next()?);
        let rgba: Vec<f64> = words.map(|w| w.parse().ok()).collect::<Option<_>>()?;
        let rgba = match rgba.as_slice() {
            [] => None,
            [r, g, b, a] => Some([*r, *g, *b, *a]),
            _ => return None,
        };
        if !path.is_file() {
            return None;
        }
        parts.push(MeshPart { path, rgba });
    }
    (!parts.is_empty()).then_some((parts, triangles))
}

fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut tmp = tempfile_in(dir)?;
    tmp.1.write_all(bytes)?;
    tmp.1.sync_all()?;
    drop(tmp.1);
    std::fs::rename(&tmp.0, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp.0);
    })
}

/// A new file beside `dir`'s entries, named by the process and a counter.
fn tempfile_in(dir: &Path) -> std::io::Result<(PathBuf, std::fs::File)> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let path = dir.join(format!(".tmp-{}-{n}", std::process::id()));
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&path)?;
    Ok((path, file))
}

/// MuJoCo's binary `.msh`: four little-endian i32 counts (vertices, normals, texture
/// coordinates, faces), then the vertices and normals as f32 triples and the faces as i32
/// triples.
fn msh_bytes(vertices: &[[f32; 3]], normals: &[[f32; 3]], faces: &[[u32; 3]]) -> Vec<u8> {
    let mut out = Vec::with_capacity(16 + 12 * (vertices.len() + normals.len() + faces.len()));
    for n in [vertices.len(), normals.len(), 0, faces.len()] {
        out.extend_from_slice(&(n as i32).to_le_bytes());
    }
    for v in vertices.iter().chain(normals) {
        for x in v {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }
    for f in faces {
        for i in f {
            out.extend_from_slice(&(*i as i32).to_le_bytes());
        }
    }
    out
}

/// The meshes of one colour, merged.
struct Group {
    rgba: Option<[f64; 4]>,
    vertices: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    faces: Vec<[u32; 3]>,
    with_normals: bool,
}

fn convert(
    link: &str,
    uri: &str,
    source: &Path,
    cache: &Path,
    ext: &str,
) -> Result<Prepared, RobotError> {
    let io_at = |path: &Path, e: std::io::Error| RobotError::Io {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let bytes = std::fs::read(source).map_err(|e| io_at(source, e))?;
    let digest = xxhash_rust::xxh3::xxh3_128(&bytes);
    let key = format!("{digest:032x}-v{CONVERTER_VERSION}");
    let manifest = cache.join(format!("{key}.parts"));
    if let Some((parts, triangles)) = read_manifest(cache, &manifest) {
        return Ok(Prepared::Parts(parts, triangles));
    }
    let loader = mesh_loader::Loader::default();
    let loaded = match ext {
        "stl" => loader.load_stl_from_slice(&bytes, source),
        "obj" => loader.load_obj_from_slice(&bytes, source),
        _ => loader.load_collada_from_slice(&bytes, source),
    };
    let scene = loaded.map_err(|e| RobotError::BadMesh {
        link: link.into(),
        uri: uri.into(),
        path: source.to_path_buf(),
        reason: e.to_string(),
    })?;
    let triangles: usize = scene.meshes.iter().map(|m| m.faces.len()).sum();
    if triangles > MAX_MESH_TRIANGLES {
        return Err(RobotError::MeshTooLarge {
            link: link.into(),
            uri: uri.into(),
            triangles,
            max: MAX_MESH_TRIANGLES,
        });
    }
    // One part per colour: the meshes of a material are merged (their faces re-indexed).
    let mut groups: Vec<Group> = Vec::new();
    for (k, mesh) in scene.meshes.iter().enumerate() {
        if mesh.faces.is_empty() {
            continue;
        }
        let nv = mesh.vertices.len();
        if mesh.faces.iter().flatten().any(|&i| i as usize >= nv) {
            return Err(RobotError::BadMesh {
                link: link.into(),
                uri: uri.into(),
                path: source.to_path_buf(),
                reason: "a face names a vertex the mesh does not have".into(),
            });
        }
        let rgba = scene
            .materials
            .get(k)
            .and_then(|m| m.color.diffuse)
            // Colours are stored as f32: rounded to 6 decimals, 0.2 reads as 0.2.
            .map(|c| c.map(|x| (f64::from(x) * 1e6).round() / 1e6))
            .filter(|c| c.iter().all(|x| x.is_finite()));
        let g = match groups.iter().position(|g| g.rgba == rgba) {
            Some(g) => g,
            None => {
                groups.push(Group {
                    rgba,
                    vertices: Vec::new(),
                    normals: Vec::new(),
                    faces: Vec::new(),
                    with_normals: true,
                });
                groups.len() - 1
            }
        };
        let Group {
            vertices,
            normals,
            faces,
            with_normals,
            ..
        } = &mut groups[g];
        let base = vertices.len() as u32;
        vertices.extend_from_slice(&mesh.vertices);
        if *with_normals && mesh.normals.len() == nv {
            normals.extend_from_slice(&mesh.normals);
        } else {
            *with_normals = false;
        }
        faces.extend(mesh.faces.iter().map(|f| f.map(|i| i + base)));
    }
    if groups.is_empty() {
        return Ok(Prepared::Empty);
    }
    std::fs::create_dir_all(cache).map_err(|e| io_at(cache, e))?;
    let mut text = format!("triangles {triangles}\n");
    let mut parts = Vec::new();
    for (k, g) in groups.iter().enumerate() {
        let name = format!("{key}-{k}.msh");
        let path = cache.join(&name);
        let normals: &[[f32; 3]] = if g.with_normals { &g.normals } else { &[] };
        write_atomically(&path, &msh_bytes(&g.vertices, normals, &g.faces))
            .map_err(|e| io_at(&path, e))?;
        text.push_str(&name);
        if let Some(c) = g.rgba {
            for x in c {
                text.push_str(&format!(" {x}"));
            }
        }
        text.push('\n');
        parts.push(MeshPart { path, rgba: g.rgba });
    }
    write_atomically(&manifest, text.as_bytes()).map_err(|e| io_at(&manifest, e))?;
    Ok(Prepared::Parts(parts, triangles))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn binary_stl(triangles: &[[[f32; 3]; 3]]) -> Vec<u8> {
        let mut out = vec![0u8; 80];
        out.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
        for t in triangles {
            out.extend_from_slice(&[0u8; 12]);
            for v in t {
                for x in v {
                    out.extend_from_slice(&x.to_le_bytes());
                }
            }
            out.extend_from_slice(&[0u8; 2]);
        }
        out
    }

    const TETRA: [[[f32; 3]; 3]; 4] = [
        [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.]],
        [[0., 0., 0.], [0., 0., 1.], [1., 0., 0.]],
        [[0., 0., 0.], [0., 1., 0.], [0., 0., 1.]],
        [[1., 0., 0.], [0., 0., 1.], [0., 1., 0.]],
    ];

    #[test]
    fn a_binary_stl_is_used_as_it_is_and_an_ascii_one_converted_once() {
        let dir = tempfile::tempdir().unwrap();
        let cache = dir.path().join("cache");
        let bin = dir.path().join("a.STL");
        std::fs::write(&bin, binary_stl(&TETRA)).unwrap();
        assert_eq!(
            prepare("l", "a.STL", &bin, &cache).unwrap(),
            Prepared::Parts(
                vec![MeshPart {
                    path: bin.clone(),
                    rgba: None
                }],
                4
            )
        );
        assert!(!cache.exists(), "nothing converted");
        let mut ascii = String::from("solid t\n");
        for t in TETRA {
            ascii += "facet normal 0 0 0\nouter loop\n";
            for v in t {
                ascii += &format!("vertex {} {} {}\n", v[0], v[1], v[2]);
            }
            ascii += "endloop\nendfacet\n";
        }
        ascii += "endsolid t\n";
        let text = dir.path().join("b.stl");
        std::fs::write(&text, ascii).unwrap();
        let first = prepare("l", "b.stl", &text, &cache).unwrap();
        let Prepared::Parts(parts, 4) = &first else {
            panic!("{first:?}")
        };
        let msh = std::fs::read(&parts[0].path).unwrap();
        let count = |k: usize| i32::from_le_bytes(msh[4 * k..4 * k + 4].try_into().unwrap());
        assert_eq!(count(3), 4, "four faces");
        assert_eq!(
            msh.len(),
            16 + 12 * (count(0) + count(1) + count(3)) as usize
        );
        // The second time, from the cache: the same parts, nothing written.
        let written = std::fs::metadata(&parts[0].path)
            .unwrap()
            .modified()
            .unwrap();
        assert_eq!(prepare("l", "b.stl", &text, &cache).unwrap(), first);
        assert_eq!(
            std::fs::metadata(&parts[0].path)
                .unwrap()
                .modified()
                .unwrap(),
            written
        );
        let leftovers: Vec<_> = std::fs::read_dir(&cache)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(".tmp"))
            .collect();
        assert!(leftovers.is_empty());
    }

    #[test]
    fn empty_unsupported_and_broken_meshes() {
        let dir = tempfile::tempdir().unwrap();
        let cache = dir.path().join("cache");
        let empty = dir.path().join("e.stl");
        std::fs::write(&empty, binary_stl(&[])).unwrap();
        assert_eq!(
            prepare("l", "e.stl", &empty, &cache).unwrap(),
            Prepared::Empty
        );
        let ply = dir.path().join("m.ply");
        std::fs::write(&ply, "ply\n").unwrap();
        assert_eq!(
            prepare("l", "m.ply", &ply, &cache).unwrap(),
            Prepared::Unsupported
        );
        let fake = dir.path().join("not_a_mesh.dae");
        std::fs::write(&fake, "this is not COLLADA").unwrap();
        match prepare("wrist", "not_a_mesh.dae", &fake, &cache) {
            Err(e @ RobotError::BadMesh { .. }) => {
                assert!(e.to_string().contains("wrist"), "{e}");
                assert!(e.to_string().contains("not_a_mesh.dae"), "{e}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_mesh_of_too_many_triangles_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("huge.stl");
        // 10⁷ triangles: the header says so and the size agrees (a sparse file, nothing read).
        let n: u64 = 10_000_000;
        let f = std::fs::File::create(&path).unwrap();
        f.set_len(84 + 50 * n).unwrap();
        drop(f);
        let mut head = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
        use std::io::{Seek, SeekFrom};
        head.seek(SeekFrom::Start(80)).unwrap();
        head.write_all(&(n as u32).to_le_bytes()).unwrap();
        drop(head);
        match prepare("base", "huge.stl", &path, dir.path()) {
            Err(e @ RobotError::MeshTooLarge { triangles, max, .. }) => {
                assert_eq!((triangles, max), (n as usize, MAX_MESH_TRIANGLES));
                assert!(e.to_string().contains("huge.stl"), "{e}");
            }
            other => panic!("{other:?}"),
        }
    }

    /// A triangle in centimetres in a node rotated 90° about z, inside a node moved 100 cm
    /// along x: the child's rotation applies first, then the parent's move, then the unit
    /// (mesh-loader 0.1.13 composed them the other way; third_party/mesh-loader).
    #[test]
    fn collada_node_transforms_compose_parent_after_child() {
        let dir = tempfile::tempdir().unwrap();
        let dae = dir.path().join("nested.dae");
        std::fs::write(&dae, NESTED_DAE).unwrap();
        let Prepared::Parts(parts, 1) = prepare("l", "nested.dae", &dae, dir.path()).unwrap()
        else {
            panic!("one triangle")
        };
        let msh = std::fs::read(&parts[0].path).unwrap();
        let float = |k: usize| f32::from_le_bytes(msh[16 + 4 * k..20 + 4 * k].try_into().unwrap());
        let vertices: Vec<[f32; 3]> = (0..3)
            .map(|v| [float(3 * v), float(3 * v + 1), float(3 * v + 2)])
            .collect();
        let expected = [[1.0, 0.01, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.01]];
        for (v, e) in vertices.iter().zip(expected) {
            for a in 0..3 {
                assert!((v[a] - e[a]).abs() < 1e-6, "{vertices:?}");
            }
        }
    }

    const NESTED_DAE: &str = r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimeter" meter="0.01"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="g" name="g"><mesh>
        <source id="p"><float_array id="pa" count="9">1 0 0 0 0 0 0 0 1</float_array>
          <technique_common><accessor source="#pa" count="3" stride="3"><param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
        <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
        <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene" name="scene">
      <node id="parent" name="parent" type="NODE">
        <matrix sid="transform">1 0 0 100 0 1 0 0 0 0 1 0 0 0 0 1</matrix>
        <node id="child" name="child" type="NODE">
          <matrix sid="transform">0 -1 0 0 1 0 0 0 0 0 1 0 0 0 0 1</matrix>
          <instance_geometry url="#g" name="g"/>
        </node>
      </node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"##;
}
