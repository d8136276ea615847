//! The statics server's workers: a batch's poses are solved on `n` threads, each with a
//! solver of its own, taking the next pose as they finish the last (poses differ in cost).

use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use vtt_schemas::{StaticsRequest, StaticsResponse};

use crate::{wire, StaticsSolver};

type Job = (usize, StaticsRequest);

/// Worker threads answering statics requests.
pub struct Pool {
    jobs: Option<Sender<Job>>,
    answers: Receiver<(usize, StaticsResponse)>,
    workers: Vec<JoinHandle<()>>,
}

impl Pool {
    /// `n` workers (at least one), each with a copy of `solver`.
    pub fn new(n: usize, solver: &StaticsSolver) -> Self {
        let (jobs, queue) = channel::<Job>();
        let queue = Arc::new(Mutex::new(queue));
        let (done, answers) = channel();
        let workers = (0..n.max(1))
            .map(|_| {
                let (queue, done, solver) = (queue.clone(), done.clone(), solver.clone());
                std::thread::spawn(move || loop {
                    // The lock is held only to take the next job, never while solving.
                    let job = queue.lock().map(|q| q.recv());
                    let Ok(Ok((i, req))) = job else { return };
                    if done.send((i, wire::answer(&solver, &req))).is_err() {
                        return;
                    }
                })
            })
            .collect();
        Self {
            jobs: Some(jobs),
            answers,
            workers,
        }
    }

    /// Workers in the pool.
    pub fn size(&self) -> usize {
        self.workers.len()
    }

    /// The answers to `reqs`, in their order.
    pub fn answer(&self, reqs: &[StaticsRequest]) -> Vec<StaticsResponse> {
        let jobs = self.jobs.as_ref().expect("the pool lives until dropped");
        for (i, r) in reqs.iter().enumerate() {
            jobs.send((i, *r))
                .expect("workers live as long as the pool");
        }
        let mut out = vec![StaticsResponse::default(); reqs.len()];
        for _ in reqs {
            let (i, a) = self.answers.recv().expect("every job is answered");
            out[i] = a;
        }
        out
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        self.jobs = None;
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{FrictionModel, StaticsSolver};
    use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};

    #[test]
    fn answers_come_back_in_the_order_asked_and_equal_a_single_solver() {
        let robot = Robot::new(&RobotConfig::default()).unwrap();
        let solver = StaticsSolver::new(
            robot.clone(),
            ConstraintsConfig::default(),
            FrictionModel::Cone,
        );
        let pool = Pool::new(3, &solver);
        let reqs: Vec<StaticsRequest> = (0..40)
            .map(|k| {
                let mut nodes = robot.nominal_pose();
                for p in &mut nodes {
                    p.x += 0.01 * k as f64;
                }
                let normals = vec![glam::DVec3::Z; 3];
                let mut r = vtt_robot::wire::request(
                    k,
                    &nodes,
                    &[0, 1, 2],
                    &normals,
                    0.3 + 0.01 * k as f64,
                );
                r.request_id = k;
                r
            })
            .collect();
        let answers = pool.answer(&reqs);
        let feasible = vtt_schemas::StaticsStatus::Feasible as u32;
        assert_eq!(answers[0].status, feasible, "the nominal pose stands");
        for (k, (r, a)) in reqs.iter().zip(&answers).enumerate() {
            assert_eq!(a.request_id, k as u64);
            let one = wire::answer(&solver, r);
            assert_eq!(
                (a.status, a.member_forces),
                (one.status, one.member_forces),
                "request {k}"
            );
        }
    }
}
