//! Clearing what an earlier run or merge left in a directory: its manifest first, the traces
//! tethermc wrote, then the tables and folders it names.

use crate::campaign::error::RunError;
use crate::campaign::layout::{is_trace_name, orphaned_temporaries, MANIFEST_FILE, TRACES_DIR};
use crate::campaign::manifest::listed_traces;
use std::path::Path;

pub(crate) fn mkdir(path: &Path) -> Result<(), RunError> {
    std::fs::create_dir_all(path).map_err(|source| RunError::OutputDir {
        path: path.to_path_buf(),
        source,
    })
}

/// Removes the temporaries an earlier writer of `dir` left when it was killed before its
/// rename ([`orphaned_temporaries`]): a table's, the manifest's, a trace's.
pub(crate) fn remove_orphaned_temporaries(dir: &Path) -> Result<(), RunError> {
    orphaned_temporaries(dir)
        .iter()
        .try_for_each(|path| remove_if_there(path))
}

/// Removes the file `path` if there is one.
pub(crate) fn remove_if_there(path: &Path) -> Result<(), RunError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(RunError::Io {
            path: path.to_path_buf(),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// Removes from `dir`, those that exist, in this order: the manifest (so that what stays no
/// longer passes for complete), the traces tethermc wrote ([`clear_traces`]), the directories
/// `subdirs`, the files `files`. Returns what `traces/` keeps: the entries it did not write.
pub(crate) fn clear_outputs(
    dir: &Path,
    subdirs: &[&str],
    files: &[&str],
) -> Result<Vec<String>, RunError> {
    let remove_file = |name: &str| remove_if_there(&dir.join(name));
    let listed: Vec<std::ffi::OsString> = listed_traces(dir)
        .iter()
        .filter_map(|p| Some(p.file_name()?.to_owned()))
        .collect();
    remove_file(MANIFEST_FILE)?;
    let kept = clear_traces(&dir.join(TRACES_DIR), &listed)?;
    for sub in subdirs {
        let path = dir.join(sub);
        if path.is_dir() {
            std::fs::remove_dir_all(&path).map_err(|source| RunError::Io { path, source })?;
        }
    }
    files.iter().try_for_each(|name| remove_file(name))?;
    Ok(kept)
}

/// Removes from the directory `traces` the files tethermc wrote there: those `listed` by
/// name, and those named as its traces are ([`is_trace_name`]), so that no trace of an
/// earlier run stays to pass for one of the next. Anything else stays (a user's notes, a
/// Foxglove layout, a subfolder); their names are returned, sorted, a directory's with a
/// trailing `/`. An emptied `traces/` goes too.
fn clear_traces(traces: &Path, listed: &[std::ffi::OsString]) -> Result<Vec<String>, RunError> {
    let io = |source| RunError::Io {
        path: traces.to_path_buf(),
        source,
    };
    // A file in its place stays for the run to report where it writes the traces.
    if !traces.is_dir() {
        return Ok(Vec::new());
    }
    let entries = std::fs::read_dir(traces).map_err(io)?;
    let mut kept = Vec::new();
    for entry in entries {
        let entry = entry.map_err(io)?;
        let name = entry.file_name();
        let is_dir = entry.file_type().map_err(io)?.is_dir();
        if !is_dir && (listed.contains(&name) || is_trace_name(&name.to_string_lossy())) {
            remove_if_there(&entry.path())?;
        } else {
            kept.push(format!(
                "{}{}",
                name.to_string_lossy(),
                if is_dir { "/" } else { "" }
            ));
        }
    }
    kept.sort();
    if kept.is_empty() {
        std::fs::remove_dir(traces).map_err(io)?;
    }
    Ok(kept)
}
