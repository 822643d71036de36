//! The threads behind `VecLiftEnv`: the environments in one chunk per core,
//! the calling thread stepping the first and a long-lived worker thread
//! each of the others, every chunk back before an error or a panic is
//! reported.

use std::panic::AssertUnwindSafe;
use std::sync::mpsc;
use std::thread::JoinHandle;

use limb_sim::{EnvStep, LiftEnv, SimError};

/// One environment per action row: step it where `active`, else `None`.
fn step_chunk(
    envs: &mut [LiftEnv],
    acts: &[Vec<f64>],
    active: &[bool],
) -> std::result::Result<Vec<Option<EnvStep>>, SimError> {
    envs.iter_mut()
        .zip(acts)
        .zip(active)
        .map(|((e, a), &on)| if on { e.step(a).map(Some) } else { Ok(None) })
        .collect()
}

/// A worker's job: its chunk of environments (moved to it and back, their
/// worlds staying where they are on the heap), their actions and flags.
struct Job {
    envs: Vec<LiftEnv>,
    acts: Vec<Vec<f64>>,
    active: Vec<bool>,
}

/// What a worker sends back: the chunk, and its steps or the panic that
/// interrupted them.
type Done = (Vec<LiftEnv>, std::thread::Result<std::result::Result<Vec<Option<EnvStep>>, SimError>>);

/// How long a waiting thread polls its channel before it sleeps: a
/// vector step's Python side between two steps is well under this, so the
/// worker is awake when the next job comes (waking a sleeping thread costs
/// tens of microseconds on a virtual machine); an idle vector env sleeps.
const SPIN: std::time::Duration = std::time::Duration::from_millis(2);

/// The next message of `rx`, polled for [`SPIN`] and then waited for;
/// `None` once its sender is gone.
fn next<T>(rx: &mpsc::Receiver<T>) -> Option<T> {
    let t0 = std::time::Instant::now();
    while t0.elapsed() < SPIN {
        match rx.try_recv() {
            Ok(v) => return Some(v),
            Err(mpsc::TryRecvError::Disconnected) => return None,
            Err(mpsc::TryRecvError::Empty) => std::hint::spin_loop(),
        }
    }
    rx.recv().ok()
}

/// A thread that lives as long as the vector env and steps one chunk of it
/// per vector step: the same core keeps the same worlds in its cache, and
/// no thread is started per step.
struct Worker {
    jobs: Option<mpsc::Sender<Job>>,
    done: mpsc::Receiver<Done>,
    handle: Option<JoinHandle<()>>,
}

impl Worker {
    fn spawn() -> std::io::Result<Self> {
        let (jobs, inbox) = mpsc::channel::<Job>();
        let (outbox, done) = mpsc::channel::<Done>();
        let handle = std::thread::Builder::new().name("limb-vec-env".into()).spawn(move || {
            while let Some(mut job) = next(&inbox) {
                let r = std::panic::catch_unwind(AssertUnwindSafe(|| {
                    step_chunk(&mut job.envs, &job.acts, &job.active)
                }));
                if outbox.send((job.envs, r)).is_err() {
                    break;
                }
            }
        })?;
        Ok(Self { jobs: Some(jobs), done, handle: Some(handle) })
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        // Closing the job channel ends the worker's loop.
        self.jobs.take();
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// The environments and the workers that step all but the first chunk of
/// them (the calling thread steps that one).
pub(crate) struct Pool {
    pub(crate) envs: Vec<LiftEnv>,
    workers: Vec<Worker>,
}

impl Pool {
    /// No environments, no workers (before the first build).
    pub(crate) fn empty() -> Self {
        Self { envs: Vec::new(), workers: Vec::new() }
    }

    /// `envs` with a worker for each core but the caller's, at most one
    /// per environment but the first.
    pub(crate) fn new(envs: Vec<LiftEnv>) -> std::io::Result<Self> {
        let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
        let workers = (1..cores.min(envs.len())).map(|_| Worker::spawn()).collect::<std::io::Result<_>>()?;
        Ok(Self { envs, workers })
    }

    /// Step the environments with `acts` where `active`, in one chunk per
    /// thread. A worker that is gone (it cannot be, short of a crash) has
    /// its chunk stepped by the caller.
    pub(crate) fn step(
        &mut self,
        acts: &[Vec<f64>],
        active: &[bool],
    ) -> std::result::Result<Vec<Option<EnvStep>>, SimError> {
        let n = self.envs.len();
        let per = n.div_ceil(self.workers.len() + 1).max(1);
        // The chunks after the first go out, the last first (split_off
        // leaves the front in place).
        let mut sent: Vec<Option<&Worker>> = Vec::new();
        let mut local: Vec<Job> = Vec::new();
        for (k, w) in self.workers.iter().enumerate().rev() {
            let lo = ((k + 1) * per).min(n);
            let hi = ((k + 2) * per).min(n);
            let job = Job {
                envs: self.envs.split_off(lo),
                acts: acts[lo..hi].to_vec(),
                active: active[lo..hi].to_vec(),
            };
            let refused = match &w.jobs {
                Some(tx) => tx.send(job).err().map(|e| e.0),
                None => Some(job),
            };
            match refused {
                None => sent.push(Some(w)),
                Some(job) => {
                    local.push(job);
                    sent.push(None);
                }
            }
        }
        let first = per.min(n);
        // Caught like a worker's, so that every chunk comes back first.
        let mine = std::panic::catch_unwind(AssertUnwindSafe(|| {
            step_chunk(&mut self.envs, &acts[..first], &active[..first])
        }));
        let mut failed = None;
        let mut out = match mine {
            Ok(r) => r,
            Err(_) => {
                failed = Some(SimError::Simulation("stepping the first chunk panicked".into()));
                Ok(Vec::new())
            }
        };
        // Collect in order (sent and local are last-first), every chunk
        // back before any error is returned.
        let mut local = local.into_iter().rev();
        for w in sent.into_iter().rev() {
            let back = match w {
                Some(w) => next(&w.done),
                None => local.next().map(|mut job| {
                    let r = Ok(step_chunk(&mut job.envs, &job.acts, &job.active));
                    (job.envs, r)
                }),
            };
            let Some((mut envs, r)) = back else {
                failed.get_or_insert(SimError::Simulation("a worker stopped with its environments".into()));
                continue;
            };
            self.envs.append(&mut envs);
            match r {
                Ok(Ok(part)) => {
                    if let Ok(v) = out.as_mut() {
                        v.extend(part);
                    }
                }
                Ok(Err(e)) => {
                    failed.get_or_insert(e);
                }
                Err(_) => {
                    failed.get_or_insert(SimError::Simulation("a worker panicked".into()));
                }
            }
        }
        if let Some(e) = failed {
            return Err(e);
        }
        out
    }
}
