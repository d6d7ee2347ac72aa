//! Ranks as threads of one process, exchanging messages over channels: the decomposition
//! runs and is tested without MPI, with exactly the message pattern an MPI run has.

use std::sync::mpsc::{channel, Receiver, Sender};

use super::{Comm, CommError};

/// One rank of a group of in-process ranks (see [`LocalRanks::run`]).
pub struct LocalRanks {
    rank: usize,
    size: usize,
    /// `to[r]`: the channel to rank r.
    to: Vec<Sender<Vec<f64>>>,
    /// `from[r]`: the channel from rank r.
    from: Vec<Receiver<Vec<f64>>>,
}

impl LocalRanks {
    /// Runs `f` on `size` ranks (>= 1), each on its own thread with its own communicator, and
    /// returns their results in rank order. A rank that panics makes the others' waits fail
    /// with [`CommError::PeerGone`] instead of hanging, and its panic is passed on.
    pub fn run<R: Send>(size: usize, f: impl Fn(&LocalRanks) -> R + Sync) -> Vec<R> {
        let size = size.max(1);
        let mut to: Vec<Vec<Sender<Vec<f64>>>> = (0..size).map(|_| Vec::new()).collect();
        let mut from: Vec<Vec<Receiver<Vec<f64>>>> = (0..size).map(|_| Vec::new()).collect();
        for dst in from.iter_mut() {
            for src in to.iter_mut() {
                let (tx, rx) = channel();
                src.push(tx);
                dst.push(rx);
            }
        }
        let comms: Vec<LocalRanks> = to
            .into_iter()
            .zip(from)
            .enumerate()
            .map(|(rank, (to, from))| LocalRanks {
                rank,
                size,
                to,
                from,
            })
            .collect();
        let f = &f;
        std::thread::scope(|s| {
            let handles: Vec<_> = comms
                .into_iter()
                .map(|comm| s.spawn(move || f(&comm)))
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
                .collect()
        })
    }

    fn send(&self, dest: usize, data: Vec<f64>) -> Result<(), CommError> {
        self.to[dest].send(data).map_err(|_| CommError::PeerGone {
            rank: dest,
            me: self.rank,
        })
    }

    fn receive(&self, source: usize) -> Result<Vec<f64>, CommError> {
        self.from[source].recv().map_err(|_| CommError::PeerGone {
            rank: source,
            me: self.rank,
        })
    }
}

impl Comm for LocalRanks {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.size
    }

    fn shift(
        &self,
        dest: Option<usize>,
        send: &[f64],
        source: Option<usize>,
        recv: &mut [f64],
    ) -> Result<(), CommError> {
        // Channels never block the sender, so sending first cannot deadlock.
        if let Some(d) = dest {
            self.send(d, send.to_vec())?;
        }
        if let Some(s) = source {
            let got = self.receive(s)?;
            if got.len() != recv.len() {
                return Err(CommError::Length {
                    rank: s,
                    me: self.rank,
                    expected: recv.len(),
                    got: got.len(),
                });
            }
            recv.copy_from_slice(&got);
        }
        Ok(())
    }

    fn gather(&self, root: usize, send: &[f64]) -> Result<Option<Vec<Vec<f64>>>, CommError> {
        if self.rank != root {
            self.send(root, send.to_vec())?;
            return Ok(None);
        }
        (0..self.size)
            .map(|r| {
                if r == root {
                    Ok(send.to_vec())
                } else {
                    self.receive(r)
                }
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }

    fn broadcast(&self, root: usize, data: &mut Vec<f64>) -> Result<(), CommError> {
        if self.rank == root {
            for r in (0..self.size).filter(|&r| r != root) {
                self.send(r, data.clone())?;
            }
        } else {
            *data = self.receive(root)?;
        }
        Ok(())
    }

    fn all_min(&self, values: &mut [u64]) -> Result<(), CommError> {
        let bits: Vec<f64> = values.iter().map(|&v| f64::from_bits(v)).collect();
        let mut result = bits.clone();
        if let Some(all) = self.gather(0, &bits)? {
            for other in &all {
                for (m, v) in result.iter_mut().zip(other) {
                    if v.to_bits() < m.to_bits() {
                        *m = *v;
                    }
                }
            }
        }
        self.broadcast(0, &mut result)?;
        for (v, r) in values.iter_mut().zip(&result) {
            *v = r.to_bits();
        }
        Ok(())
    }
}
