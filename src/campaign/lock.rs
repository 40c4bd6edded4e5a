//! The locks of a run directory. One writer at a time holds [`LOCK_FILE`] ([`lock_dir`]);
//! readers hold [`READ_LOCK_FILE`] shared while a writer takes it exclusive only to switch the
//! directory from one state to another ([`read_lock`], [`switch_over`]).

use super::error::RunError;
use super::layout::{LOCK_FILE, READ_LOCK_FILE};
use super::shard::shards_in;
use std::path::Path;

/// The exclusive lock on a directory that one process writes, held while this lives. The
/// system releases it when the process ends, however it ends (kill -9 included), so a lock is
/// never stale.
#[derive(Debug)]
pub struct DirLock {
    _file: std::fs::File,
}

/// What [`lock_dir`] found.
#[derive(Debug)]
pub enum Locked {
    Held(DirLock),
    /// Another process holds the lock; `pid` as the lock file records it (empty when it
    /// records none).
    Busy {
        pid: String,
    },
    /// The file system cannot lock (an NFS mount without a lock manager, Lustre without
    /// flock): nothing stops two writers there.
    Unsupported,
}

/// Locks `dir` (which exists) for writing, through `dir/.tethermc.lock`, which is opened
/// without following a symbolic link and created with the mode the umask gives. The holder
/// records its pid there; a lock file this user cannot write (another user's) is locked
/// read-only and records no pid.
pub fn lock_dir(dir: &Path) -> std::io::Result<Locked> {
    use std::io::Write;
    let path = dir.join(LOCK_FILE);
    let (mut file, writable) = open_lock_file(&path)?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            let pid = std::fs::read_to_string(&path).unwrap_or_default();
            return Ok(Locked::Busy {
                pid: pid.trim().to_string(),
            });
        }
        Err(std::fs::TryLockError::Error(e)) if cannot_lock(&e) => return Ok(Locked::Unsupported),
        Err(std::fs::TryLockError::Error(e)) => return Err(e),
    }
    if writable {
        file.set_len(0)?;
        write!(file, "{}", std::process::id())?;
    }
    Ok(Locked::Held(DirLock { _file: file }))
}

/// Opens (creating it with the umask's mode) the lock file `path` of a writer, without
/// following a symbolic link; read-only when it is another user's, which flock allows.
/// Returns the file and whether it is open for writing.
fn open_lock_file(path: &Path) -> std::io::Result<(std::fs::File, bool)> {
    use std::os::unix::fs::OpenOptionsExt;
    let open = |write: bool| {
        std::fs::OpenOptions::new()
            .read(true)
            .write(write)
            .create(write)
            .truncate(false)
            .custom_flags(libc::O_NOFOLLOW)
            .open(path)
    };
    match open(true) {
        Ok(file) => Ok((file, true)),
        Err(e) if e.kind() == std::io::ErrorKind::PermissionDenied && path.is_file() => {
            Ok((open(false)?, false))
        }
        Err(e) => Err(e),
    }
}

/// A lock on [`READ_LOCK_FILE`], shared or exclusive, held while this lives; holds nothing
/// where the file system cannot lock or a reader may not create the file.
#[derive(Debug)]
pub struct ReadLock {
    _file: Option<std::fs::File>,
}

/// Waits for any switch-over in `dir` to end, then holds `dir` in its present state (a
/// finished run, or an unfinished one) for a reader, until the guard is dropped.
pub fn read_lock(dir: &Path) -> std::io::Result<ReadLock> {
    switch_lock(dir, false)
}

/// Waits for the readers of `dir` to finish, then keeps new ones out until the guard is
/// dropped: for a writer about to replace one state of the directory by another.
pub fn switch_over(dir: &Path) -> std::io::Result<ReadLock> {
    switch_lock(dir, true)
}

/// The lock of [`read_lock`] (shared) or [`switch_over`] (exclusive). The writer creates the
/// file, or opens it read-only when it is another user's (flock needs no write access); a
/// reader only opens it, read-only, and reads unlocked where there is none (no writer has
/// been there to wait for) or the file system cannot lock.
fn switch_lock(dir: &Path, exclusive: bool) -> std::io::Result<ReadLock> {
    use std::os::unix::fs::OpenOptionsExt;
    let path = dir.join(READ_LOCK_FILE);
    let opened = if exclusive {
        open_lock_file(&path).map(|(file, _)| file)
    } else {
        std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NOFOLLOW)
            .open(&path)
    };
    let file = match opened {
        Ok(file) => file,
        Err(e) if exclusive => return Err(e),
        Err(_) => return Ok(ReadLock { _file: None }),
    };
    let locked = if exclusive {
        file.lock()
    } else {
        file.lock_shared()
    };
    match locked {
        Ok(()) => Ok(ReadLock { _file: Some(file) }),
        Err(e) if cannot_lock(&e) => Ok(ReadLock { _file: None }),
        Err(e) => Err(e),
    }
}

/// The pid (as recorded, maybe empty) of the process that holds the lock on `dir` right now,
/// if one does: a run still writing there. Probed with a shared lock, released at once.
pub fn writer_of(dir: &Path) -> Option<String> {
    use std::os::unix::fs::OpenOptionsExt;
    let path = dir.join(LOCK_FILE);
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NOFOLLOW)
        .open(&path)
        .ok()?;
    match file.try_lock_shared() {
        Err(std::fs::TryLockError::WouldBlock) => Some(
            std::fs::read_to_string(&path)
                .unwrap_or_default()
                .trim()
                .to_string(),
        ),
        _ => None,
    }
}

/// The file system does not lock: no lock manager (ENOLCK), no flock (ENOSYS, EOPNOTSUPP),
/// or flock emulated by fcntl (NFS), which locks only files open for writing (EBADF).
fn cannot_lock(e: &std::io::Error) -> bool {
    matches!(
        e.raw_os_error(),
        Some(libc::ENOLCK | libc::ENOSYS | libc::EOPNOTSUPP | libc::EBADF)
    )
}

/// The lock on `dir` for this process's run or merge (`None` where the file system cannot
/// lock), or why it cannot be had.
pub(crate) fn lock(dir: &Path) -> Result<Option<DirLock>, RunError> {
    match lock_dir(dir) {
        Ok(Locked::Held(lock)) => Ok(Some(lock)),
        Ok(Locked::Unsupported) => Ok(None),
        Ok(Locked::Busy { pid }) => Err(RunError::Busy {
            dir: dir.to_path_buf(),
            pid,
        }),
        Err(source) => Err(RunError::Io {
            path: dir.join(LOCK_FILE),
            source,
        }),
    }
}

/// The locks on every shard directory of `top` ([`lock`]), in shard order.
pub(crate) fn lock_shards(top: &Path) -> Result<Vec<Option<DirLock>>, RunError> {
    shards_in(top).iter().map(|s| lock(&s.dir(top))).collect()
}

/// [`switch_over`] of `dir`, or why it cannot be had.
pub(crate) fn take_switch_over(dir: &Path) -> Result<ReadLock, RunError> {
    switch_over(dir).map_err(|source| RunError::Io {
        path: dir.join(READ_LOCK_FILE),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_directory_is_locked_by_one_holder_at_a_time() {
        let tmp = tempfile::tempdir().unwrap();
        let Locked::Held(first) = lock_dir(tmp.path()).unwrap() else {
            panic!("not free")
        };
        // Another open file description is another holder, even in this process.
        let Locked::Busy { pid } = lock_dir(tmp.path()).unwrap() else {
            panic!("not held")
        };
        assert_eq!(pid, std::process::id().to_string());
        assert_eq!(writer_of(tmp.path()), Some(pid));
        drop(first);
        assert_eq!(writer_of(tmp.path()), None);
        assert!(
            matches!(lock_dir(tmp.path()).unwrap(), Locked::Held(_)),
            "released"
        );
        // A symbolic link in its place is not followed.
        let target = tmp.path().join("elsewhere");
        std::fs::write(&target, "precious").unwrap();
        std::fs::remove_file(tmp.path().join(LOCK_FILE)).unwrap();
        std::os::unix::fs::symlink(&target, tmp.path().join(LOCK_FILE)).unwrap();
        assert!(lock_dir(tmp.path()).is_err());
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious");
        std::fs::remove_file(tmp.path().join(LOCK_FILE)).unwrap();
        std::fs::remove_file(&target).unwrap();
        assert!(matches!(lock_dir(tmp.path()).unwrap(), Locked::Held(_)));
        assert_eq!(
            crate::campaign::inspect::foreign_entry(tmp.path()),
            None,
            "the lock file is not someone's file"
        );
    }
}
