//! A live receiver: a UDP socket read on its own thread, packets assembled into revolutions.
//!
//! [`Receiver::bind`] opens the socket and starts the thread; the thread blocks in `recv`,
//! stamps each datagram with the host clock on arrival, feeds a [`ScanAssembler`] and queues the
//! revolutions it completes; [`Receiver::next`] takes them, waiting up to a given time. Nothing
//! the consumer does (planning, Python holding its interpreter lock) slows the thread: when the
//! consumer falls behind, the oldest queued revolution is dropped and counted.
//!
//! Losses are counted two ways. Datagrams of 1266 bytes carry a UDP sequence number (the
//! Pandar40P's optional trailer): each skipped number is a lost datagram until it arrives late
//! ([`SequenceTracker`]). Without numbers, losses show as azimuth gaps in the decoder's
//! [`DecodeStats`]. A datagram that is not a valid packet is counted by reason and skipped.
//!
//! The stream ends cleanly when no datagram has arrived for the idle timeout, when
//! [`Receiver::stop`] is called (or the receiver dropped), or on a socket error (kept as text).

use std::collections::VecDeque;
use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use thiserror::Error;

use crate::error::ConfigError;
use crate::packet::{PACKET_LEN, PACKET_LEN_WITH_SEQUENCE};
use crate::scan::{DecodeStats, Revolution, ScanAssembler};

/// How often the receive thread wakes without traffic to check for a stop request.
const POLL: Duration = Duration::from_millis(20);
/// The largest UDP payload (bytes): longer datagrams cannot exist, so none is cut short.
const MAX_DATAGRAM: usize = 65_536;

/// Settings of a [`Receiver`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReceiverConfig {
    /// Address and port to bind; port 0 lets the system choose (see [`Receiver::local_addr`]).
    /// The sensor sends to port 2368 by default.
    pub bind: SocketAddr,
    /// The stream ends when no datagram has arrived for this long. Default 1 s (ten periods of
    /// a 10 Hz sensor).
    pub idle_timeout: Duration,
    /// Revolutions kept for the consumer; when full, the oldest is dropped and counted.
    /// Default 4.
    pub queue: usize,
    /// Kernel receive buffer requested (bytes, `SO_RCVBUF`; the kernel caps it at
    /// `net.core.rmem_max`); 0 keeps the system's default. Default 4 MiB, about a second of
    /// dual-return packets, so a scheduling hiccup of the thread loses nothing.
    pub recv_buffer: usize,
}

impl Default for ReceiverConfig {
    /// `0.0.0.0:2368`, 1 s idle timeout, 4 queued revolutions, 4 MiB receive buffer.
    fn default() -> Self {
        Self {
            bind: SocketAddr::from(([0, 0, 0, 0], 2368)),
            idle_timeout: Duration::from_secs(1),
            queue: 4,
            recv_buffer: 4 << 20,
        }
    }
}

impl ReceiverConfig {
    /// Checks that the idle timeout is at least 1 ms and at most a day, and the queue holds
    /// 1 to 1024 revolutions.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.idle_timeout < Duration::from_millis(1)
            || self.idle_timeout > Duration::from_secs(86_400)
        {
            return Err(ConfigError {
                name: "idle_timeout",
                reason: format!("must be in [1 ms, 1 day], got {:?}", self.idle_timeout),
            });
        }
        if !(1..=1024).contains(&self.queue) {
            return Err(ConfigError {
                name: "queue",
                reason: format!("must be in 1..=1024, got {}", self.queue),
            });
        }
        Ok(())
    }
}

/// Why a [`Receiver`] could not start.
#[derive(Debug, Error)]
pub enum ReceiverError {
    /// A setting out of range.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The socket could not be bound or set up (address in use, no such interface, ...).
    #[error("cannot receive on {addr}: {source}")]
    Socket {
        /// The address asked for.
        addr: SocketAddr,
        /// The system's error.
        source: io::Error,
    },
}

/// Why a stream ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StreamEnd {
    /// No datagram arrived for the idle timeout.
    IdleTimeout,
    /// [`Receiver::stop`] was called.
    Stopped,
    /// The socket failed; the system's message.
    SocketError(String),
}

/// One revolution as received, with host-clock stamps (seconds since the UNIX epoch).
#[derive(Debug, Clone, PartialEq)]
pub struct Received {
    /// The revolution.
    pub revolution: Revolution,
    /// Arrival of the first datagram after the previous revolution was completed (for the
    /// first revolution: the first datagram of the stream).
    pub first_arrival: f64,
    /// Arrival of the datagram that completed it (its points cross the cut azimuth): the moment
    /// the revolution became whole.
    pub completed_arrival: f64,
}

/// What [`Receiver::next`] found.
#[derive(Debug, Clone, PartialEq)]
pub enum Next {
    /// A revolution, oldest first.
    Revolution(Box<Received>),
    /// None arrived within the wait; the stream goes on.
    Pending,
    /// The stream is over and every revolution has been taken.
    Ended(StreamEnd),
}

/// Counts of a [`SequenceTracker`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SequenceCounts {
    /// Datagrams that carried a sequence number.
    pub numbered: u64,
    /// Numbers skipped and not (yet) received: the lost datagrams.
    pub lost: u64,
    /// Datagrams that arrived after a higher number (late); each fills one lost slot.
    pub out_of_order: u64,
    /// Datagrams repeating the highest number seen.
    pub duplicates: u64,
    /// Jumps of more than [`SequenceTracker::RESTART`] either way, taken as a sensor restart.
    pub restarts: u64,
    /// The first number seen (since the last restart). Datagrams lost before it or after
    /// `highest` cannot be known; between them, without restarts, every number is received or
    /// lost: `numbered − duplicates + lost == highest − first + 1` (modulo 2³²).
    pub first: Option<u32>,
    /// The highest number seen.
    pub highest: Option<u32>,
}

/// Counts lost and late datagrams from their sequence numbers (u32, wrapping).
///
/// `lost` is exact for streams without duplicates: a gap of `k` numbers counts `k` lost, a
/// late arrival of one of them takes one back. A jump of more than [`Self::RESTART`] numbers
/// (forwards or back) restarts the count from the new number.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SequenceTracker {
    counts: SequenceCounts,
}

impl SequenceTracker {
    /// Jumps larger than this are a restart of the sender, not losses (over 4 minutes of
    /// packets at 3,600 per second).
    pub const RESTART: i64 = 1 << 20;

    /// Records one datagram's number.
    pub fn see(&mut self, seq: u32) {
        let c = &mut self.counts;
        c.numbered += 1;
        let Some(high) = c.highest else {
            (c.first, c.highest) = (Some(seq), Some(seq));
            return;
        };
        let step = i64::from(seq.wrapping_sub(high) as i32);
        if step.abs() > Self::RESTART {
            c.restarts += 1;
            (c.first, c.highest) = (Some(seq), Some(seq));
        } else if step > 0 {
            c.lost += (step - 1) as u64;
            c.highest = Some(seq);
        } else if step == 0 {
            c.duplicates += 1;
        } else {
            c.out_of_order += 1;
            c.lost = c.lost.saturating_sub(1);
        }
    }

    /// The counts so far.
    pub fn counts(&self) -> SequenceCounts {
        self.counts
    }
}

/// Everything a [`Receiver`] counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReceiverStats {
    /// Datagrams received (valid or not).
    pub datagrams: u64,
    /// Their payload bytes.
    pub bytes: u64,
    /// The decoder's counts: packets accepted, rejected by reason, points, azimuth gaps.
    pub decode: DecodeStats,
    /// Sequence numbers of the accepted 1266-byte packets.
    pub sequence: SequenceCounts,
    /// Revolutions queued for the consumer.
    pub revolutions: u64,
    /// Revolutions dropped from a full queue (the consumer fell behind).
    pub revolutions_dropped: u64,
}

struct State {
    queue: VecDeque<Received>,
    stats: ReceiverStats,
    ended: Option<StreamEnd>,
}

struct Shared {
    state: Mutex<State>,
    ready: Condvar,
    stop: AtomicBool,
    capacity: usize,
}

impl Shared {
    // The thread never panics while holding the lock, so a poisoned lock holds usable data.
    fn lock(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn publish(&self, done: &mut Vec<Received>, stats: ReceiverStats, ended: Option<StreamEnd>) {
        let mut st = self.lock();
        // The queue's own drops are counted here, not by the thread: keep them.
        st.stats = ReceiverStats {
            revolutions_dropped: st.stats.revolutions_dropped,
            ..stats
        };
        let fresh = !done.is_empty() || ended.is_some();
        for r in done.drain(..) {
            if st.queue.len() >= self.capacity {
                st.queue.pop_front();
                st.stats.revolutions_dropped += 1;
            }
            st.queue.push_back(r);
        }
        if ended.is_some() {
            st.ended = ended;
        }
        drop(st);
        if fresh {
            self.ready.notify_all();
        }
    }
}

/// A Pandar40P stream received on a UDP socket by a thread of its own (see the module docs).
///
/// Dropping the receiver stops the thread and closes the socket.
pub struct Receiver {
    shared: Arc<Shared>,
    local: SocketAddr,
    thread: Mutex<Option<JoinHandle<()>>>,
}

impl Receiver {
    /// Binds the socket and starts receiving into `assembler`.
    pub fn bind(assembler: ScanAssembler, config: ReceiverConfig) -> Result<Self, ReceiverError> {
        config.validate()?;
        let socket_error = |source| ReceiverError::Socket {
            addr: config.bind,
            source,
        };
        let socket = UdpSocket::bind(config.bind).map_err(socket_error)?;
        socket
            .set_read_timeout(Some(POLL.min(config.idle_timeout)))
            .map_err(socket_error)?;
        if config.recv_buffer > 0 {
            // Best effort: a smaller buffer only makes losses likelier, and they are counted.
            let _ = set_recv_buffer(&socket, config.recv_buffer);
        }
        let local = socket.local_addr().map_err(socket_error)?;
        let shared = Arc::new(Shared {
            state: Mutex::new(State {
                queue: VecDeque::new(),
                stats: ReceiverStats::default(),
                ended: None,
            }),
            ready: Condvar::new(),
            stop: AtomicBool::new(false),
            capacity: config.queue,
        });
        let worker = Arc::clone(&shared);
        let idle = config.idle_timeout;
        let thread = std::thread::Builder::new()
            .name("pandar-receiver".into())
            .spawn(move || receive(&socket, assembler, &worker, idle))
            .map_err(socket_error)?;
        Ok(Self {
            shared,
            local,
            thread: Mutex::new(Some(thread)),
        })
    }

    /// The address actually bound (its port is the system's choice when asked for port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// The oldest revolution not yet taken, waiting up to `wait` (`None`: until one arrives or
    /// the stream ends).
    pub fn next(&self, wait: Option<Duration>) -> Next {
        let deadline = wait.map(|w| Instant::now() + w);
        let mut st = self.shared.lock();
        loop {
            if let Some(r) = st.queue.pop_front() {
                return Next::Revolution(Box::new(r));
            }
            if let Some(end) = &st.ended {
                return Next::Ended(end.clone());
            }
            st = match deadline {
                None => self
                    .shared
                    .ready
                    .wait(st)
                    .unwrap_or_else(|e| e.into_inner()),
                Some(d) => {
                    let now = Instant::now();
                    if now >= d {
                        return Next::Pending;
                    }
                    let (g, _) = self
                        .shared
                        .ready
                        .wait_timeout(st, d - now)
                        .unwrap_or_else(|e| e.into_inner());
                    g
                }
            };
        }
    }

    /// The counts so far.
    pub fn stats(&self) -> ReceiverStats {
        self.shared.lock().stats
    }

    /// Why the stream ended, once it has (revolutions may still be queued).
    pub fn ended(&self) -> Option<StreamEnd> {
        self.shared.lock().ended.clone()
    }

    /// Stops the thread (within about 20 ms) and waits for it; queued revolutions stay
    /// available. Calling it again does nothing.
    pub fn stop(&self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        let handle = self.thread.lock().unwrap_or_else(|e| e.into_inner()).take();
        if let Some(h) = handle {
            let _ = h.join();
        }
    }
}

impl Drop for Receiver {
    fn drop(&mut self) {
        self.stop();
    }
}

impl std::fmt::Debug for Receiver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Receiver")
            .field("local_addr", &self.local)
            .finish_non_exhaustive()
    }
}

fn unix_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// The receive thread: read, stamp, decode, queue, until stopped, idle or failed.
fn receive(socket: &UdpSocket, mut asm: ScanAssembler, shared: &Shared, idle: Duration) {
    let mut buf = vec![0u8; MAX_DATAGRAM];
    let mut seq = SequenceTracker::default();
    let mut stats = ReceiverStats::default();
    let mut done: Vec<Received> = Vec::new();
    let mut last_rx = Instant::now();
    let mut start: Option<f64> = None;
    let end = loop {
        if shared.stop.load(Ordering::Relaxed) {
            break StreamEnd::Stopped;
        }
        match socket.recv(&mut buf) {
            Ok(n) => {
                let now = unix_now();
                last_rx = Instant::now();
                let bytes = buf.get(..n).unwrap_or_default();
                stats.datagrams += 1;
                stats.bytes += n as u64;
                let first = *start.get_or_insert(now);
                let accepted = asm.push_bytes(bytes).is_ok();
                if let (true, Some(tail)) = (accepted, sequence_number(bytes)) {
                    seq.see(tail);
                }
                take_ready(&mut asm, &mut done, &mut stats, first, now);
                if !done.is_empty() {
                    start = Some(now); // the completing datagram begins the next one
                }
                stats.decode = *asm.stats();
                stats.sequence = seq.counts();
                shared.publish(&mut done, stats, None);
            }
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                if last_rx.elapsed() >= idle {
                    break StreamEnd::IdleTimeout;
                }
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => break StreamEnd::SocketError(e.to_string()),
        }
    };
    asm.finish();
    let now = unix_now();
    take_ready(&mut asm, &mut done, &mut stats, start.unwrap_or(now), now);
    stats.decode = *asm.stats();
    shared.publish(&mut done, stats, Some(end));
}

/// The trailing sequence number of a 1266-byte datagram.
fn sequence_number(bytes: &[u8]) -> Option<u32> {
    if bytes.len() != PACKET_LEN_WITH_SEQUENCE {
        return None;
    }
    let tail: [u8; 4] = bytes.get(PACKET_LEN..)?.try_into().ok()?;
    Some(u32::from_le_bytes(tail))
}

fn take_ready(
    asm: &mut ScanAssembler,
    done: &mut Vec<Received>,
    stats: &mut ReceiverStats,
    first: f64,
    now: f64,
) {
    while let Some(revolution) = asm.pop_revolution() {
        stats.revolutions += 1;
        done.push(Received {
            revolution,
            first_arrival: first,
            completed_arrival: now,
        });
    }
}

#[cfg(unix)]
fn set_recv_buffer(socket: &UdpSocket, bytes: usize) -> io::Result<()> {
    use std::os::unix::io::AsRawFd;
    let value = libc::c_int::try_from(bytes).unwrap_or(libc::c_int::MAX);
    // SAFETY: the descriptor belongs to `socket`, which outlives the call; the option value is
    // a live `c_int` whose exact size is passed, as setsockopt(2) requires for SO_RCVBUF.
    let rc = unsafe {
        libc::setsockopt(
            socket.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_RCVBUF,
            (&value as *const libc::c_int).cast(),
            std::mem::size_of::<libc::c_int>() as libc::socklen_t,
        )
    };
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

#[cfg(not(unix))]
fn set_recv_buffer(_socket: &UdpSocket, _bytes: usize) -> io::Result<()> {
    Ok(())
}
