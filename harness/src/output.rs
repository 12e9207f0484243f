//! Writing a case's report so that a failed run never leaves a half-written directory over an
//! earlier good one: everything goes into a staging directory that is renamed into place.

use std::collections::BTreeMap;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// A staging directory for one case's output.
#[derive(Debug)]
pub struct Staging {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl Staging {
    /// Creates `root/.CASE.staging-PID/` (and `root` if needed).
    pub fn new(root: &Path, case: &str) -> io::Result<Self> {
        let staging = root.join(format!(".{case}.staging-{}", std::process::id()));
        Self::fresh(root, case, staging)
    }

    /// `staging` (under `root`) created empty, for the report `root/CASE`.
    fn fresh(root: &Path, case: &str, staging: PathBuf) -> io::Result<Self> {
        fs::create_dir_all(root)?;
        if staging.exists() {
            fs::remove_dir_all(&staging)?;
        }
        fs::create_dir_all(&staging)?;
        Ok(Self {
            target: root.join(case),
            staging,
            committed: false,
        })
    }

    /// Creates `root/.CASE.partial/` afresh: the staging directory of a run that writes
    /// checkpoints, named without the process id so that `resume` finds it after a kill.
    pub fn partial(root: &Path, case: &str) -> io::Result<Self> {
        Self::fresh(root, case, Self::partial_path(root, case))
    }

    /// Takes over `root/.CASE.partial/` as it is (a run being resumed: its checkpoint and the
    /// snapshots it wrote).
    pub fn reopen(root: &Path, case: &str) -> io::Result<Self> {
        let staging = Self::partial_path(root, case);
        if !staging.is_dir() {
            return Err(io::Error::new(
                io::ErrorKind::NotFound,
                format!("{} is not a directory", staging.display()),
            ));
        }
        Ok(Self {
            target: root.join(case),
            staging,
            committed: false,
        })
    }

    /// `root/.CASE.partial`.
    pub fn partial_path(root: &Path, case: &str) -> PathBuf {
        root.join(format!(".{case}.partial"))
    }

    /// Where the case writes.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Replaces `root/CASE` with the staging directory.
    pub fn commit(mut self) -> io::Result<()> {
        let old = self.target.with_file_name(format!(
            ".{}.old-{}",
            self.target
                .file_name()
                .and_then(|s| s.to_str())
                .unwrap_or("case"),
            std::process::id()
        ));
        if self.target.exists() {
            if old.exists() {
                fs::remove_dir_all(&old)?;
            }
            fs::rename(&self.target, &old)?;
        }
        fs::rename(&self.staging, &self.target)?;
        self.committed = true;
        if old.exists() {
            fs::remove_dir_all(&old)?;
        }
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
        }
    }
}

/// Every file under `dir` (recursively), by its path relative to `dir`, with its bytes: what
/// the tests compare of two runs' outputs (determinism, resume, refused input).
pub fn read_tree(dir: &Path) -> io::Result<BTreeMap<PathBuf, Vec<u8>>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d)? {
            let p = e?.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).expect("below dir").to_path_buf();
                out.insert(rel, fs::read(&p)?);
            }
        }
    }
    Ok(out)
}

/// Writes `path` by writing a temporary sibling and renaming it.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&Path) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let tmp = path.with_file_name(format!(
        ".{}.tmp-{}",
        path.file_name().and_then(|s| s.to_str()).unwrap_or("out"),
        std::process::id()
    ));
    match write(&tmp) {
        Ok(()) => {
            fs::rename(&tmp, path)?;
            Ok(())
        }
        Err(e) => {
            let _ = fs::remove_file(&tmp);
            Err(e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_run_leaves_the_old_report() {
        let root = tempfile::tempdir().unwrap();
        let s = Staging::new(root.path(), "c").unwrap();
        fs::write(s.path().join("metrics.csv"), "good").unwrap();
        s.commit().unwrap();
        let s = Staging::new(root.path(), "c").unwrap();
        fs::write(s.path().join("metrics.csv"), "half").unwrap();
        drop(s);
        assert_eq!(
            fs::read_to_string(root.path().join("c/metrics.csv")).unwrap(),
            "good"
        );
        let names: Vec<_> = fs::read_dir(root.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }
}
