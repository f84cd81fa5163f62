//! A small job pool for long training jobs: `workers` threads take jobs in index order, each
//! on its own rayon pool of `cores / workers` threads (so two workers on two cores each train
//! on one core), and the first failure stops the others from starting new jobs. Results come
//! back in job order.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::error::{LabError, Result};

/// Jobs at once for `workers` (0 = one per core), never more than `jobs`.
pub fn effective_workers(workers: usize, jobs: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let w = if workers > 0 { workers } else { cores };
    w.clamp(1, jobs.max(1))
}

/// Runs `job(k)` for every `k < n` on `workers` threads (see the module doc), each job on a
/// pool of `threads` threads (0: `cores / workers`); `done(k, &r)` is called as each job
/// succeeds. Returns every result in order, or the first error.
pub fn run_jobs<T: Send>(
    n: usize,
    workers: usize,
    threads: usize,
    job: &(dyn Fn(usize) -> Result<T> + Sync),
    done: &(dyn Fn(usize, &T) + Sync),
) -> Result<Vec<T>> {
    let workers = effective_workers(workers, n);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = if threads > 0 {
        threads
    } else {
        (cores / workers).max(1)
    };
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let results: Mutex<Vec<Option<Result<T>>>> = Mutex::new((0..n).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build();
                loop {
                    if failed.load(Ordering::SeqCst) {
                        return;
                    }
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    if k >= n {
                        return;
                    }
                    let r = match &pool {
                        Ok(pool) => pool.install(|| job(k)),
                        Err(e) => Err(LabError::Config(format!(
                            "cannot start a training thread pool: {e}"
                        ))),
                    };
                    match &r {
                        Ok(v) => done(k, v),
                        Err(_) => failed.store(true, Ordering::SeqCst),
                    }
                    if let Ok(mut all) = results.lock() {
                        all[k] = Some(r);
                    }
                }
            });
        }
    });
    let results = results
        .into_inner()
        .map_err(|_| LabError::Config("a job thread panicked".into()))?;
    let mut out = Vec::with_capacity(n);
    let mut first_err = None;
    for r in results {
        match r {
            Some(Ok(v)) => out.push(v),
            Some(Err(e)) => {
                first_err.get_or_insert(e);
            }
            None => {}
        }
    }
    match first_err {
        Some(e) => Err(e),
        None if out.len() == n => Ok(out),
        None => Err(LabError::Config(format!(
            "{} of {n} jobs produced no result",
            n - out.len()
        ))),
    }
}

/// CPU seconds the calling thread has used so far (`CLOCK_THREAD_CPUTIME_ID`); `None` where
/// the platform does not report it. A job on a one-thread pool runs on its worker thread, so
/// the difference around it is the job's cost on one core whatever else the machine ran.
pub fn thread_cpu_seconds() -> Option<f64> {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `ts` is a valid, writable timespec; the call only writes into it.
        let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        (rc == 0).then_some(ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9)
    }
    #[cfg(not(unix))]
    {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thread_cpu_time_counts_work_not_sleep() {
        let Some(t0) = thread_cpu_seconds() else {
            return;
        };
        std::thread::sleep(std::time::Duration::from_millis(50));
        let slept = thread_cpu_seconds().unwrap() - t0;
        let mut x = 0u64;
        let t1 = thread_cpu_seconds().unwrap();
        for i in 0..30_000_000u64 {
            // black_box per step: the optimiser cannot fold the loop into a formula
            x = std::hint::black_box(x.wrapping_mul(31).wrapping_add(i));
        }
        let busy = thread_cpu_seconds().unwrap() - t1;
        assert!(slept < 0.02, "sleeping cost {slept} s of CPU");
        assert!(busy > 0.005, "a busy loop cost {busy} s of CPU");
    }

    #[test]
    fn results_in_order_and_first_error_wins() {
        let out = run_jobs(7, 3, 1, &|k| Ok(k * k), &|_, _| {}).unwrap();
        assert_eq!(out, vec![0, 1, 4, 9, 16, 25, 36]);
        let err = run_jobs(
            5,
            1,
            0,
            &|k| {
                if k == 2 {
                    Err(LabError::Config("job 2".into()))
                } else {
                    Ok(k)
                }
            },
            &|_, _| {},
        )
        .unwrap_err();
        assert!(err.to_string().contains("job 2"), "{err}");
    }
}
