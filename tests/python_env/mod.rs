//! The Python of the independent readers (PyPI `mcap`, `pyarrow`): `$TETHERMC_PYTHON` when set
//! (`.ci/run` sets it), else the repository's `.venv`, created on first use from
//! `scripts/requirements.txt`, so that a plain `cargo test` works on a fresh machine with
//! python3 and access to PyPI. `TETHERMC_SKIP_PYTHON=1` skips these checks explicitly.

use std::fs::OpenOptions;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// The interpreter, or `None` when the user asked to skip.
pub fn python() -> Option<PathBuf> {
    if std::env::var("TETHERMC_SKIP_PYTHON").as_deref() == Ok("1") {
        eprintln!("skipped: TETHERMC_SKIP_PYTHON=1");
        return None;
    }
    if let Some(p) = std::env::var_os("TETHERMC_PYTHON") {
        return Some(p.into());
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let venv_python = root.join(".venv/bin/python");
    let ready = root.join(".venv/.tethermc-ready");
    if ready.exists() {
        return Some(venv_python);
    }
    // One test process provisions; the others wait for it.
    let lock = root.join(".venv.lock");
    match OpenOptions::new().write(true).create_new(true).open(&lock) {
        Ok(_) => {
            let result = provision(root, &venv_python);
            let _ = std::fs::remove_file(&lock);
            if let Err(why) = result {
                panic!(
                    "could not set up the Python readers in .venv ({why}); install python3 with \
                     venv, or set TETHERMC_PYTHON to an interpreter with the packages of \
                     scripts/requirements.txt, or TETHERMC_SKIP_PYTHON=1 to skip"
                );
            }
            std::fs::write(&ready, "").unwrap();
        }
        Err(_) => {
            while lock.exists() && !ready.exists() {
                std::thread::sleep(Duration::from_millis(200));
            }
            assert!(ready.exists(), "another test failed to set up .venv");
        }
    }
    Some(venv_python)
}

fn provision(root: &Path, venv_python: &Path) -> Result<(), String> {
    let run = |cmd: &mut Command| -> Result<(), String> {
        let status = cmd.status().map_err(|e| format!("{cmd:?}: {e}"))?;
        status
            .success()
            .then_some(())
            .ok_or(format!("{cmd:?} failed: {status}"))
    };
    if !venv_python.exists() {
        run(Command::new("python3")
            .args(["-m", "venv"])
            .arg(root.join(".venv")))?;
    }
    run(Command::new(venv_python)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "-r",
        ])
        .arg(root.join("scripts/requirements.txt")))
}
