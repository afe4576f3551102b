//! Where a URDF's mesh URIs point: `package://`, `file://` and relative paths.

use std::path::{Path, PathBuf};

use crate::RobotError;

/// Mesh formats MuJoCo 3.17 loads itself.
const LOADABLE: [&str; 3] = ["stl", "obj", "msh"];

/// Resolves mesh URIs against the URDF's directory and a list of package directories.
#[derive(Debug, Clone, Default)]
pub struct MeshResolver {
    base: PathBuf,
    packages: Vec<PathBuf>,
}

/// A resolved mesh file.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFile {
    /// The URI as the URDF wrote it.
    pub uri: String,
    /// The file (absolute when the URDF's directory was).
    pub path: PathBuf,
    /// Whether MuJoCo can load it (STL, OBJ, MSH); other formats (COLLADA `.dae`) are
    /// replaced when the MJCF is written.
    pub loadable: bool,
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
        }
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
        let loadable = extension(&path).is_some_and(|e| LOADABLE.contains(&e.as_str()));
        Ok(MeshFile {
            uri: uri.into(),
            path,
            loadable,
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

fn extension(path: &Path) -> Option<String> {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn package_relative_and_missing_uris() {
        let dir = std::env::temp_dir().join(format!("imitgym-mesh-{}", std::process::id()));
        let pkg = dir.join("my_robot").join("meshes");
        std::fs::create_dir_all(&pkg).unwrap();
        std::fs::write(pkg.join("a.stl"), b"solid a\nendsolid a\n").unwrap();
        std::fs::write(pkg.join("b.DAE"), b"<COLLADA/>").unwrap();
        let r = MeshResolver {
            base: dir.join("my_robot"),
            packages: vec![dir.clone()],
        };
        let m = r.resolve("l", "package://my_robot/meshes/a.stl").unwrap();
        assert_eq!(m.path, pkg.join("a.stl"));
        assert!(m.loadable);
        assert!(!r.resolve("l", "meshes/b.DAE").unwrap().loadable);
        let by_name = MeshResolver {
            base: dir.clone(),
            packages: vec![dir.join("my_robot")],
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
