//! What a run costs the machine: CPU clocks and peak memory (Linux; `None` or zero elsewhere).

use std::time::Instant;

/// When a run started, on the wall clock and on the process's CPU clock.
#[derive(Debug, Clone, Copy)]
pub struct Start {
    wall: Instant,
    cpu_s: f64,
}

impl Start {
    pub fn now() -> Self {
        Start {
            wall: Instant::now(),
            cpu_s: process_cpu_s(),
        }
    }

    /// Wall seconds since the start.
    pub fn wall_s(&self) -> f64 {
        self.wall.elapsed().as_secs_f64()
    }

    /// CPU seconds the process has used since the start.
    pub fn cpu_s(&self) -> f64 {
        process_cpu_s() - self.cpu_s
    }
}

/// CPU seconds consumed so far by the calling thread.
pub fn thread_cpu_s() -> f64 {
    cpu_clock_s(libc::CLOCK_THREAD_CPUTIME_ID)
}

/// CPU seconds consumed so far by every thread of this process (ours, rayon's and polars').
pub fn process_cpu_s() -> f64 {
    cpu_clock_s(libc::CLOCK_PROCESS_CPUTIME_ID)
}

fn cpu_clock_s(clock: libc::clockid_t) -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid, exclusive pointer.
    if unsafe { libc::clock_gettime(clock, &mut ts) } != 0 {
        return 0.0;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// CPU seconds consumed so far by the worker threads of `pool`, summed.
pub fn pool_cpu_s(pool: &rayon::ThreadPool) -> f64 {
    pool.broadcast(|_| thread_cpu_s()).iter().sum()
}

/// Peak resident memory of this process, in MiB, from `/proc/self/status` (Linux only).
pub fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_clocks_count_work_done() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let (thread0, process0, pool0) = (thread_cpu_s(), process_cpu_s(), pool_cpu_s(&pool));
        // About 20 ms of arithmetic on this thread and on each worker.
        let spin = || {
            let start = thread_cpu_s();
            let mut x = 1.0_f64;
            while thread_cpu_s() - start < 0.02 {
                for _ in 0..1000 {
                    x = std::hint::black_box(x * 1.000_000_1);
                }
            }
        };
        spin();
        pool.broadcast(|_| spin());
        let thread = thread_cpu_s() - thread0;
        let workers = pool_cpu_s(&pool) - pool0;
        let process = process_cpu_s() - process0;
        assert!(thread >= 0.02, "{thread}");
        assert!(workers >= 0.04, "{workers}");
        // The process clock holds this thread and the workers.
        assert!(
            process >= thread + workers - 1e-3,
            "{process} < {thread} + {workers}"
        );
        assert!(peak_rss_mib().is_some_and(|m| m > 0.0));
    }
}
