//! Campaign directories as users meet them: whether a directory holds a tethermc run (so that
//! a fresh run may clear what an earlier one left there) or someone else's files, and the
//! commands tethermc's messages suggest for one, built in one place so that they agree.

use super::parts::{MANIFEST_FILE, PARTS_DIR, STATE_FILE};
use super::shard::{shards_in, Shard};
use super::spec::RESOLVED_HEADER;
use super::table::CAMPAIGN_FILE;
use std::path::Path;
use std::sync::OnceLock;

static PROGRAM: OnceLock<String> = OnceLock::new();

/// Sets how the commands in tethermc's messages call the binary (the command line sets it
/// once, to the name it was called by: `target/debug/tethermc` after `cargo run`).
pub fn set_program(name: String) {
    // Set once per process; a second call keeps the first name.
    let _ = PROGRAM.set(name);
}

/// How the commands in messages call the binary: as set, else `tethermc`.
pub fn program() -> &'static str {
    PROGRAM.get().map_or("tethermc", String::as_str)
}

/// `tethermc merge TOP`.
pub fn merge_command(top: &Path) -> String {
    format!("{} merge {}", program(), top.display())
}

/// The name of an entry of `dir` when `dir` holds someone else's files: it shows no sign of a
/// tethermc run (below) and has an entry a run would not have put there before it starts.
/// `None` for a run directory, an empty or a missing one.
///
/// A run is recognised by what only tethermc writes ([`is_run_dir`]). Before any of it exists
/// a directory may hold hidden files, the Slurm script's `slurm/`, logs (`*.log`, `*.out`: a
/// redirected run, `nohup.out`, Slurm's `slurm-%j.out`), a volume's `lost+found`, and the
/// temporaries of shards starting at the same moment (`campaign.toml.*.tmp`). The directory is listed once, so a shard that starts while
/// another writes its first files sees either their temporaries or the finished ones.
pub fn foreign_entry(dir: &Path) -> Option<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    if is_run_dir(dir) {
        return None;
    }
    // A first run stopped between making parts/ and renaming its run.json into it.
    let parts_begun = || {
        std::fs::read_dir(dir.join(PARTS_DIR)).is_ok_and(|entries| {
            entries
                .filter_map(Result::ok)
                .all(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        })
    };
    let before_a_run = |name: &str| {
        name.starts_with('.')
            || ["slurm", "lost+found"].contains(&name)
            || (name == PARTS_DIR && parts_begun())
            || name.ends_with(".log")
            || name.ends_with(".out")
            || (name.starts_with(&format!("{CAMPAIGN_FILE}.")) && name.ends_with(".tmp"))
    };
    names.into_iter().find(|name| !before_a_run(name))
}

/// `dir` holds a tethermc run, finished or not: the resolved `campaign.toml` (its first line),
/// `parts/run.json`, a `manifest.json` naming the tethermc version, or `shards/I-of-N/`.
pub fn is_run_dir(dir: &Path) -> bool {
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap_or_default();
    read(CAMPAIGN_FILE).starts_with(RESOLVED_HEADER)
        || dir.join(PARTS_DIR).join(STATE_FILE).is_file()
        || read(MANIFEST_FILE).contains("\"tethermc_version\"")
        || !shards_in(dir).is_empty()
}

/// The file a run or a merge locks in the directory it writes. It stays when they end (taking
/// it away could let two processes lock two files of one name); only the lock goes.
pub const LOCK_FILE: &str = ".tethermc.lock";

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

/// The file that keeps readers and a writer's switch-overs apart: readers hold it shared, a
/// run or a merge holds it exclusive only while it replaces one state of the directory by
/// another (clearing an earlier run, publishing its manifest and removing its parts).
pub const READ_LOCK_FILE: &str = ".tethermc.read.lock";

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

/// The command that runs the campaign of the directory `top` into it, or its `shard` ("3/8",
/// or "I/8" as a placeholder), continuing what an interrupted run left (`--resume` starts
/// afresh when there is nothing to continue).
pub fn resume_command(top: &Path, shard: Option<&str>) -> String {
    let campaign = top.join(CAMPAIGN_FILE).display().to_string();
    run_command(&campaign, top, shard, true)
}

/// `tethermc run CAMPAIGN --out TOP [--shard S] [--resume]`.
pub fn run_command(campaign: &str, top: &Path, shard: Option<&str>, resume: bool) -> String {
    format!(
        "{} run {campaign} --out {}{}{}",
        program(),
        top.display(),
        shard.map_or(String::new(), |s| format!(" --shard {s}")),
        if resume { " --resume" } else { "" }
    )
}

/// The command that runs into `dir` again, a campaign directory or a shard's
/// (`TOP/shards/I-of-N/`, run as `--out TOP --shard I/N`): with `resume`, the campaign the
/// directory holds, continued; without, a fresh run of the campaign the user means (the
/// placeholder `CAMPAIGN.toml`).
pub fn rerun_command(dir: &Path, resume: bool) -> String {
    let (top, shard) = match as_shard_dir(dir) {
        Some((top, shard)) => (top, Some(shard.to_string())),
        None => (dir, None),
    };
    let campaign = if resume {
        top.join(CAMPAIGN_FILE).display().to_string()
    } else {
        "CAMPAIGN.toml".to_string()
    };
    run_command(&campaign, top, shard.as_deref(), resume)
}

/// How to complete an N-way split of `top`: the shards `left` to run or continue, and the
/// command for each.
pub fn shards_hint(top: &Path, count: u64, left: &[u64]) -> String {
    match left {
        [] => format!(
            "every shard of {count} has its manifest, but their tables cannot be read as this \
             campaign's (does {} still hold the campaign they ran?)",
            top.join(CAMPAIGN_FILE).display()
        ),
        [one] => format!(
            "run or continue shard {one} of {count} with `{}`",
            resume_command(top, Some(&format!("{one}/{count}")))
        ),
        _ => format!(
            "run or continue shards {} of {count} with `{}`",
            index_ranges(left),
            resume_command(top, Some(&format!("I/{count}")))
        ),
    }
}

/// [`shards_hint`] for the shards of `top`'s N-way split that have not finished, but for
/// those being written right now, which are said to be.
pub fn unfinished_shards_hint(top: &Path, count: u64) -> String {
    let finished = super::shard::finished_shards(top);
    let (running, left): (Vec<u64>, Vec<u64>) = (0..count)
        .filter(|&index| !finished.contains(&Shard { index, count }))
        .partition(|&index| writer_of(&Shard { index, count }.dir(top)).is_some());
    let writing = match running.as_slice() {
        [] => return shards_hint(top, count, &left),
        [one] => format!("shard {one} of {count} is being written now"),
        _ => format!(
            "shards {} of {count} are being written now",
            index_ranges(&running)
        ),
    };
    if left.is_empty() {
        writing
    } else {
        format!("{writing}; {}", shards_hint(top, count, &left))
    }
}

/// The shard of `dir` when it is a shard directory `TOP/shards/I-of-N/`, with TOP.
pub fn as_shard_dir(dir: &Path) -> Option<(&Path, Shard)> {
    let shard = Shard::from_dir_name(&dir.file_name()?.to_string_lossy())?;
    let shards = dir.parent()?;
    (shards.file_name()? == super::shard::SHARDS_DIR).then_some((shards.parent()?, shard))
}

/// Sorted indices as ranges: "0-3, 5, 7-9".
fn index_ranges(indices: &[u64]) -> String {
    let mut ranges: Vec<(u64, u64)> = Vec::new();
    for &i in indices {
        match ranges.last_mut() {
            Some((_, end)) if *end + 1 == i => *end = i,
            _ => ranges.push((i, i)),
        }
    }
    let shown: Vec<String> = ranges
        .iter()
        .map(|&(a, b)| {
            if a == b {
                a.to_string()
            } else {
                format!("{a}-{b}")
            }
        })
        .collect();
    shown.join(", ")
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
            foreign_entry(tmp.path()),
            None,
            "the lock file is not someone's file"
        );
    }

    #[test]
    fn indices_read_as_ranges() {
        assert_eq!(index_ranges(&[0, 1, 2, 3, 5, 7, 8, 9]), "0-3, 5, 7-9");
        assert_eq!(index_ranges(&[4]), "4");
        let many: Vec<u64> = (0..998).chain([999]).collect();
        assert_eq!(index_ranges(&many), "0-997, 999");
    }

    #[test]
    fn a_shard_directory_names_its_campaign_directory() {
        let (top, shard) = as_shard_dir(Path::new("/r/c/shards/2-of-4")).unwrap();
        assert_eq!(
            (top, shard),
            (Path::new("/r/c"), Shard { index: 2, count: 4 })
        );
        assert!(as_shard_dir(Path::new("/r/c/other/2-of-4")).is_none());
        assert!(as_shard_dir(Path::new("/r/c")).is_none());
    }

    #[test]
    fn what_counts_as_a_run_directory() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let write = |name: &str, text: &str| std::fs::write(dir.join(name), text).unwrap();
        assert_eq!(foreign_entry(&dir.join("missing")), None);
        assert_eq!(foreign_entry(dir), None, "empty");
        // What may be there before a run's first file.
        for name in [".gitkeep", "run.log", "nohup.out", "campaign.toml.4242.tmp"] {
            write(name, "");
        }
        std::fs::create_dir_all(dir.join("slurm")).unwrap();
        std::fs::create_dir_all(dir.join("lost+found")).unwrap();
        assert_eq!(foreign_entry(dir), None);
        // Names a run clears, without a sign that a run wrote them: someone else's.
        std::fs::create_dir_all(dir.join("traces")).unwrap();
        assert_eq!(foreign_entry(dir).as_deref(), Some("traces"));
        // A campaign file of the user's is not the resolved one a run writes.
        write(CAMPAIGN_FILE, "name = \"mine\"\n");
        assert!(foreign_entry(dir).is_some());
        write(CAMPAIGN_FILE, &format!("{RESOLVED_HEADER}\nname = \"c\"\n"));
        assert_eq!(foreign_entry(dir), None);
        std::fs::remove_file(dir.join(CAMPAIGN_FILE)).unwrap();
        std::fs::remove_dir(dir.join("traces")).unwrap();
        // Generic names count only with tethermc's content; a parts/ that a first run began
        // (empty, or its run.json not yet renamed into place) is its own.
        std::fs::create_dir_all(dir.join(PARTS_DIR)).unwrap();
        assert_eq!(foreign_entry(dir), None);
        write(&format!("{PARTS_DIR}/{STATE_FILE}.tmp"), "{");
        assert_eq!(foreign_entry(dir), None);
        write(&format!("{PARTS_DIR}/mine.txt"), "");
        assert_eq!(foreign_entry(dir).as_deref(), Some(PARTS_DIR));
        std::fs::remove_file(dir.join(PARTS_DIR).join("mine.txt")).unwrap();
        write(MANIFEST_FILE, "{}");
        assert_eq!(foreign_entry(dir).as_deref(), Some(MANIFEST_FILE));
        write(MANIFEST_FILE, "{\"tethermc_version\": \"0.5.0\"}");
        assert_eq!(foreign_entry(dir), None);
        std::fs::remove_file(dir.join(MANIFEST_FILE)).unwrap();
        write(&format!("{PARTS_DIR}/{STATE_FILE}"), "{}");
        assert_eq!(foreign_entry(dir), None);
    }
}
