//! Where a URDF's mesh URIs point: `package://`, `file://` and relative paths.

use std::path::PathBuf;

use crate::RobotError;

use crate::mesh_convert::{MeshPart, Prepared, prepare};

/// Resolves mesh URIs against the URDF's directory and a list of package directories, and
/// makes the files loadable for MuJoCo (converted into a cache directory when they are not).
#[derive(Debug, Clone, Default)]
pub struct MeshResolver {
    base: PathBuf,
    packages: Vec<PathBuf>,
    cache: PathBuf,
}

/// What a mesh file holds, as imitgym reads it.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshContent {
    /// The files MuJoCo loads (the source itself, or its conversion), and the triangles.
    Parts {
        /// One per material of the source.
        parts: Vec<MeshPart>,
        /// The source's triangle count (0 when not counted: MuJoCo's own `.msh`).
        triangles: usize,
    },
    /// A mesh without a triangle: its shape is left out, with a warning.
    Empty,
    /// A format imitgym does not read: replaced when the MJCF is written, with a warning.
    Unsupported,
}

/// A resolved mesh file.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFile {
    /// The URI as the URDF wrote it.
    pub uri: String,
    /// The file (absolute when the URDF's directory was).
    pub path: PathBuf,
    /// What MuJoCo is given of it.
    pub content: MeshContent,
}

impl MeshFile {
    /// Whether MuJoCo loads it (as it is, or converted).
    pub fn loadable(&self) -> bool {
        matches!(self.content, MeshContent::Parts { .. })
    }
}

/// Where converted meshes go when no directory is given: `imitgym-meshes` in the system's
/// temporary directory (entries are keyed by content, so processes share it safely).
pub fn default_mesh_cache() -> PathBuf {
    std::env::temp_dir().join("imitgym-meshes")
}

impl MeshResolver {
    /// Relative URIs resolve against `base` (the URDF's directory); `package://NAME/...`
    /// against `packages`, then the directories of `ROS_PACKAGE_PATH`. A package directory
    /// `D` holds package `NAME` when `D` itself is named `NAME` or when `D/NAME` exists.
    pub fn new(base: impl Into<PathBuf>, packages: &[PathBuf]) -> Self {
        let mut packages = packages.to_vec();
        if let Some(ros) = std::env::var_os("ROS_PACKAGE_PATH") {
            packages.extend(std::env::split_paths(&ros).filter(|p| !p.as_os_str().is_empty()));
        }
        // Absolute paths, so that the MJCF's mesh files resolve wherever it is compiled.
        let absolute = |p: PathBuf| std::fs::canonicalize(&p).unwrap_or(p);
        MeshResolver {
            base: absolute(base.into()),
            packages: packages.into_iter().map(absolute).collect(),
            cache: default_mesh_cache(),
        }
    }

    /// The same resolver, converting meshes into `dir` (see [`default_mesh_cache`]).
    pub fn with_cache(mut self, dir: impl Into<PathBuf>) -> Self {
        self.cache = dir.into();
        self
    }

    /// The package directories searched, in order.
    pub fn packages(&self) -> &[PathBuf] {
        &self.packages
    }

    /// The file `uri` (of a mesh of `link`) names; an error when it does not exist.
    pub fn resolve(&self, link: &str, uri: &str) -> Result<MeshFile, RobotError> {
        let mut package_root = None;
        let path = if let Some(rest) = uri.strip_prefix("package://") {
            // `package:///name/…` (three slashes) is published too and means the same.
            let rest = rest.trim_start_matches('/');
            let (package, rel) = rest.split_once('/').unwrap_or((rest, ""));
            let dir = self
                .package_dir(package)
                .ok_or_else(|| RobotError::PackageNotFound {
                    link: link.into(),
                    uri: uri.into(),
                    package: package.into(),
                    searched: self.packages.clone(),
                })?;
            package_root = Some(dir.clone());
            dir.join(rel)
        } else if let Some(file) = uri.strip_prefix("file://") {
            // Absolute, or (as some generators write) relative to the URDF's directory.
            self.base.join(file)
        } else {
            self.base.join(uri)
        };
        if !path.is_file() {
            return Err(RobotError::MeshNotFound {
                link: link.into(),
                uri: uri.into(),
                path,
            });
        }
        if let Some(root) = package_root {
            let root = std::fs::canonicalize(&root).unwrap_or(root);
            let inside = std::fs::canonicalize(&path).is_ok_and(|p| p.starts_with(&root));
            if !inside {
                return Err(RobotError::MeshOutsidePackage {
                    link: link.into(),
                    uri: uri.into(),
                    package: root,
                });
            }
        }
        let content = match prepare(link, uri, &path, &self.cache)? {
            Prepared::Parts(parts, triangles) => MeshContent::Parts { parts, triangles },
            Prepared::Empty => MeshContent::Empty,
            Prepared::Unsupported => MeshContent::Unsupported,
        };
        Ok(MeshFile {
            uri: uri.into(),
            path,
            content,
        })
    }

    fn package_dir(&self, package: &str) -> Option<PathBuf> {
        self.packages.iter().find_map(|d| {
            if d.file_name().is_some_and(|n| n == package) && d.is_dir() {
                Some(d.clone())
            } else {
                let inside = d.join(package);
                inside.is_dir().then_some(inside)
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn package_relative_and_missing_uris() {
        let dir = std::env::temp_dir().join(format!("imitgym-mesh-{}", std::process::id()));
        let pkg = dir.join("my_robot").join("meshes");
        std::fs::create_dir_all(&pkg).unwrap();
        // A binary STL of one triangle, and a file of a format imitgym does not read.
        let mut stl = vec![0u8; 80];
        stl.extend_from_slice(&1u32.to_le_bytes());
        stl.extend_from_slice(&[0u8; 50]);
        std::fs::write(pkg.join("a.stl"), &stl).unwrap();
        std::fs::write(pkg.join("b.PLY"), b"ply\n").unwrap();
        let r = MeshResolver {
            base: dir.join("my_robot"),
            packages: vec![dir.clone()],
            cache: dir.join("cache"),
        };
        let m = r.resolve("l", "package://my_robot/meshes/a.stl").unwrap();
        assert_eq!(m.path, pkg.join("a.stl"));
        assert!(m.loadable());
        assert_eq!(
            r.resolve("l", "package:///my_robot/meshes/a.stl")
                .unwrap()
                .path,
            pkg.join("a.stl"),
            "three slashes"
        );
        assert!(!r.resolve("l", "meshes/b.PLY").unwrap().loadable());
        std::fs::write(dir.join("secret.stl"), &stl).unwrap();
        match r.resolve("l", "package://my_robot/../secret.stl") {
            Err(e @ RobotError::MeshOutsidePackage { .. }) => {
                assert!(e.to_string().contains("leaves its package"), "{e}")
            }
            other => panic!("{other:?}"),
        }
        let by_name = MeshResolver {
            base: dir.clone(),
            packages: vec![dir.join("my_robot")],
            cache: dir.join("cache"),
        };
        assert!(
            by_name
                .resolve("l", "package://my_robot/meshes/a.stl")
                .is_ok()
        );
        match r.resolve("l", "package://other/x.stl") {
            Err(RobotError::PackageNotFound { package, .. }) => assert_eq!(package, "other"),
            other => panic!("{other:?}"),
        }
        match r.resolve("wrist", "meshes/none.stl") {
            Err(e @ RobotError::MeshNotFound { .. }) => {
                assert!(e.to_string().contains("wrist"), "{e}")
            }
            other => panic!("{other:?}"),
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
