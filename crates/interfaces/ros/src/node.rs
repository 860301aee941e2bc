//! A ROS 1 node for blocking code: a tokio runtime of its own and roslibrust's node handle.
//! The control loop stays synchronous (the [`ambf_simulation::Plant`] seam); the node's
//! network tasks (XML-RPC, TCPROS) run on the runtime's worker thread.
use crate::error::BridgeError;
use roslibrust::ros1::{NodeHandle, Publisher, Subscriber};
use roslibrust::RosMessageType;
use std::future::Future;
use std::sync::atomic::{AtomicBool, Ordering};

use std::sync::Arc;
use std::time::Duration;

/// The master ROS's tools use: `ROS_MASTER_URI`, else `http://localhost:11311`.
pub fn master_uri_from_env() -> String {
    std::env::var("ROS_MASTER_URI")
        .ok()
        .filter(|s| !s.trim().is_empty())
        .unwrap_or_else(|| "http://localhost:11311".to_string())
}

/// How long [`Ros::settle`] gives peers to connect to a new publisher.
pub const SETTLE: Duration = Duration::from_millis(500);

/// A registered ROS 1 node with the runtime that drives it.
pub struct Ros {
    rt: tokio::runtime::Runtime,
    nh: NodeHandle,
    master: String,
    interrupted: Arc<AtomicBool>,
}

impl Ros {
    /// Registers node `name` with the master at `master` (a URI such as
    /// `http://127.0.0.1:11311`). Signals are left alone: see [`Ros::handle_signals`].
    pub fn connect(master: &str, name: &str) -> Result<Ros, BridgeError> {
        let master_err = |message: String| BridgeError::Master {
            uri: master.to_string(),
            message,
        };
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("ambf-force-ros")
            .enable_all()
            .build()
            .map_err(|e| master_err(format!("cannot start the network runtime: {e}")))?;
        let nh = rt
            .block_on(async {
                tokio::time::timeout(Duration::from_secs(10), NodeHandle::new(master, name)).await
            })
            .map_err(|_| master_err("no answer within 10 s (is a roscore running?)".into()))?
            .map_err(|e| master_err(format!("{e} (is a roscore running there?)")))?;
        let interrupted = Arc::new(AtomicBool::new(false));
        Ok(Ros {
            rt,
            nh,
            master: master.to_string(),
            interrupted,
        })
    }

    /// From now on, Ctrl-C (SIGINT) and SIGTERM set [`Ros::interrupted`] instead of ending
    /// the process, so that the loop can leave the robot safe (for a command-line program;
    /// an embedding interpreter such as Python keeps its own handlers).
    pub fn handle_signals(&self) {
        let flag = Arc::clone(&self.interrupted);
        self.rt.spawn(async move {
            // Ctrl-C (SIGINT) or SIGTERM (`kill`, `timeout`): the loop leaves the robot safe.
            let term = async {
                match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
                    Ok(mut s) => {
                        s.recv().await;
                    }
                    Err(_) => std::future::pending::<()>().await,
                }
            };
            tokio::select! {
                r = tokio::signal::ctrl_c() => if r.is_err() { return },
                () = term => {}
            }
            flag.store(true, Ordering::SeqCst);
        });
    }

    /// The master's URI.
    pub fn master(&self) -> &str {
        &self.master
    }

    /// `true` once Ctrl-C was pressed or SIGTERM received (or the flag of
    /// [`Ros::interrupt_flag`] set).
    pub fn interrupted(&self) -> bool {
        self.interrupted.load(Ordering::SeqCst)
    }

    /// The flag Ctrl-C sets, for another thread to set or watch.
    pub fn interrupt_flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.interrupted)
    }

    /// Runs a future on the node's runtime, blocking this thread.
    pub fn block_on<F: Future>(&self, f: F) -> F::Output {
        self.rt.block_on(f)
    }

    /// Subscribes to `topic`.
    pub fn subscribe<T: RosMessageType>(
        &self,
        topic: &str,
        queue: usize,
    ) -> Result<Subscriber<T>, BridgeError> {
        self.rt
            .block_on(self.nh.subscribe::<T>(topic, queue))
            .map_err(|e| BridgeError::Topic {
                topic: topic.to_string(),
                message: format!("cannot subscribe: {e}"),
            })
    }

    /// Advertises `topic`.
    pub fn advertise<T: RosMessageType>(
        &self,
        topic: &str,
        queue: usize,
        latching: bool,
    ) -> Result<Publisher<T>, BridgeError> {
        self.rt
            .block_on(self.nh.advertise::<T>(topic, queue, latching))
            .map_err(|e| BridgeError::Topic {
                topic: topic.to_string(),
                message: format!("cannot advertise: {e}"),
            })
    }

    /// Queues `msg` on `publisher` (a no-op while no subscriber is connected).
    pub fn publish<T: RosMessageType>(
        &self,
        publisher: &Publisher<T>,
        msg: &T,
    ) -> Result<(), BridgeError> {
        self.rt
            .block_on(publisher.publish(msg))
            .map_err(|e| BridgeError::Topic {
                topic: String::new(),
                message: format!("cannot publish: {e}"),
            })
    }

    /// The next message of `sub` within `timeout` (`Ok(None)` when none came); messages the
    /// queue dropped because we were late are skipped.
    pub fn next_within<T: RosMessageType>(
        &self,
        sub: &mut Subscriber<T>,
        timeout: Duration,
    ) -> Result<Option<T>, BridgeError> {
        self.rt.block_on(async {
            let deadline = tokio::time::Instant::now() + timeout;
            loop {
                // A zero timeout polls once: tokio's timer has a 1 ms resolution, so a
                // timeout of zero could wait up to a millisecond.
                let next = if timeout.is_zero() {
                    tokio::select! {
                        biased;
                        m = sub.next() => Ok(m),
                        () = std::future::ready(()) => Err(()),
                    }
                } else {
                    tokio::time::timeout_at(deadline, sub.next())
                        .await
                        .map_err(|_| ())
                };
                match next {
                    Err(_) => return Ok(None),
                    Ok(Some(Ok(m))) => return Ok(Some(m)),
                    // roslibrust does not export its error type; `Lagged` (older messages
                    // dropped from a full queue) is recognised by its name: the next one is
                    // current.
                    Ok(Some(Err(e))) if format!("{e:?}").starts_with("Lagged") => continue,
                    Ok(Some(Err(e))) => {
                        return Err(BridgeError::Mismatch(format!(
                            "a message did not decode: {e}"
                        )))
                    }
                    Ok(None) => {
                        return Err(BridgeError::Topic {
                            topic: String::new(),
                            message: "the node shut down".into(),
                        })
                    }
                }
            }
        })
    }

    /// Gives peers time to connect to publishers advertised since `since`: a subscriber
    /// learns of a new publisher from the master and then connects, and what is published
    /// before it has connected is lost (roslibrust cannot tell when it has: its
    /// `has_connected_clients` counts its own accept task). On loopback this took up to
    /// 0.45 s between two roslibrust nodes in a debug build; where the effect of a message
    /// can be seen, confirm it instead (the AMBF plant does).
    pub fn settle(&self, since: std::time::Instant) {
        std::thread::sleep(SETTLE.saturating_sub(since.elapsed()));
    }
}
