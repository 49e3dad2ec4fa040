//! Streaming (`rph stream`): holograms presented as they are produced.
//!
//! A producer thread computes frame k + 1 while frame k is presented. Between them sits a [`FrameQueue`]
//! of [`QUEUE_DEPTH`] frames, so memory stays bounded whatever the rates: when it is full (the presenter
//! is behind) the oldest waiting frame is dropped and counted; when it is empty at a presenter's tick (the
//! producer is behind) the previous frame stays up and that is counted as a repeat.
//!
//! [`present_paced`] is the presenter of the mock and the emulated controller: one tick per video frame
//! period. The window of [`crate::display::show_source`] is the presenter of `--device video` (one tick per
//! redraw). [`video_pattern_session`] brackets a run on a DLPC900 in video-pattern mode so that every way
//! out, faults included, ends with the video pattern stopped and every laser off.

use std::collections::VecDeque;
use std::sync::{Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use rph_hal::dlpc900::Dlpc900;
use rph_hal::dlpc900::plm::PlmConfig;
use rph_hal::dlpc900::video;
use rph_hal::frames::FrameList;
use rph_hal::laser::{Laser, Permille};
use rph_hal::transport::Transport;
use rph_hal::transport::emulator::Emulator;
use rph_hal::{Colour, ErrorKind, FrameTiming, PhaseSequence, Slm, SlmStatus};

/// Frames that may wait between the producer and the presenter.
pub const QUEUE_DEPTH: usize = 2;

/// What [`FrameQueue::try_take`] found.
#[derive(Debug, PartialEq, Eq)]
pub enum Take<F> {
    /// The oldest waiting frame.
    Frame(F),
    /// Nothing waiting; the producer is still at work.
    Empty,
    /// Nothing waiting and the producer has finished.
    Ended,
}

struct State<F> {
    items: VecDeque<F>,
    produced: u64,
    dropped: u64,
    finished: bool,
    closed: bool,
}

/// A bounded queue from the producer to the presenter that drops the oldest frame when full.
pub struct FrameQueue<F> {
    state: Mutex<State<F>>,
    ready: Condvar,
    depth: usize,
}

/// Frames the producer handed over, and how many of them were dropped unseen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct QueueCounts {
    /// Frames pushed.
    pub produced: u64,
    /// Frames dropped: pushed out by a newer one, or left waiting when the presenter stopped.
    pub dropped: u64,
}

impl<F> FrameQueue<F> {
    /// A queue holding at most `depth` (at least 1) waiting frames.
    pub fn new(depth: usize) -> Self {
        let state = State { items: VecDeque::new(), produced: 0, dropped: 0, finished: false, closed: false };
        FrameQueue { state: Mutex::new(state), ready: Condvar::new(), depth: depth.max(1) }
    }

    fn lock(&self) -> MutexGuard<'_, State<F>> {
        // A panic elsewhere cannot leave the counters half-updated: every update is one statement.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Hands a frame over; when `depth` frames are already waiting, the oldest is dropped (counted).
    /// Returns false, keeping nothing, once the presenter has [`FrameQueue::close`]d the queue.
    pub fn push(&self, frame: F) -> bool {
        let mut s = self.lock();
        if s.closed {
            return false;
        }
        s.produced += 1;
        if s.items.len() >= self.depth {
            s.items.pop_front();
            s.dropped += 1;
        }
        s.items.push_back(frame);
        self.ready.notify_all();
        true
    }

    /// The producer is done: once the waiting frames are taken, [`Take::Ended`].
    pub fn finish(&self) {
        self.lock().finished = true;
        self.ready.notify_all();
    }

    /// The presenter stopped: frames still waiting are dropped (counted) and later pushes refused.
    pub fn close(&self) {
        let mut s = self.lock();
        s.closed = true;
        let n = s.items.len() as u64;
        s.dropped += n;
        s.items.clear();
        self.ready.notify_all();
    }

    /// Whether the presenter has closed the queue (the producer should stop).
    pub fn is_closed(&self) -> bool {
        self.lock().closed
    }

    /// The oldest waiting frame, without waiting.
    pub fn try_take(&self) -> Take<F> {
        Self::take_from(&mut self.lock())
    }

    fn take_from(s: &mut State<F>) -> Take<F> {
        match s.items.pop_front() {
            Some(f) => Take::Frame(f),
            None if s.finished || s.closed => Take::Ended,
            None => Take::Empty,
        }
    }

    /// The oldest waiting frame, waiting up to `timeout` for one.
    pub fn wait_take(&self, timeout: Duration) -> Take<F> {
        let deadline = Instant::now() + timeout;
        let mut s = self.lock();
        loop {
            match Self::take_from(&mut s) {
                Take::Empty => {}
                t => return t,
            }
            let now = Instant::now();
            if now >= deadline {
                return Take::Empty;
            }
            s = self.ready.wait_timeout(s, deadline - now).unwrap_or_else(|p| p.into_inner()).0;
        }
    }

    /// Produced and dropped so far.
    pub fn counts(&self) -> QueueCounts {
        let s = self.lock();
        QueueCounts { produced: s.produced, dropped: s.dropped }
    }
}

/// What a presenter did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PresentCounts {
    /// New frames presented.
    pub presented: u64,
    /// Ticks at which no new frame was waiting, so the previous one stayed up.
    pub repeats: u64,
    /// From the first new frame presented to the last.
    pub elapsed: Duration,
}

impl PresentCounts {
    /// New frames presented per second (0 with fewer than two).
    pub fn fps(&self) -> f64 {
        rate(self.presented, self.elapsed)
    }
}

/// `n` events over `elapsed`, per second: (n - 1) intervals; 0 with fewer than two events.
pub fn rate(n: u64, elapsed: Duration) -> f64 {
    if n < 2 || elapsed.is_zero() { 0.0 } else { (n - 1) as f64 / elapsed.as_secs_f64() }
}

/// The presenter of the mock and the emulated controller: waits for the first frame, presents it, then
/// at every `period` tick presents the oldest waiting frame or, when none is waiting, counts a repeat,
/// until the producer has finished and nothing waits. A tick missed because presenting took longer than
/// `period` is not caught up (the next tick is one period after the late one). The first error of
/// `present` ends it.
pub fn present_paced<F, E>(
    queue: &FrameQueue<F>,
    period: Duration,
    mut present: impl FnMut(F) -> Result<(), E>,
) -> Result<PresentCounts, E> {
    let mut c = PresentCounts::default();
    let first = loop {
        match queue.wait_take(Duration::from_millis(100)) {
            Take::Frame(f) => break f,
            Take::Empty => continue,
            Take::Ended => return Ok(c),
        }
    };
    let start = Instant::now();
    present(first)?;
    c.presented = 1;
    let mut due = start + period;
    loop {
        let now = Instant::now();
        if now < due {
            std::thread::sleep(due - now);
        }
        due = (due + period).max(Instant::now());
        match queue.try_take() {
            Take::Frame(f) => {
                present(f)?;
                c.presented += 1;
                c.elapsed = start.elapsed();
            }
            Take::Empty => c.repeats += 1,
            Take::Ended => break,
        }
    }
    Ok(c)
}

/// The phase of a [`StreamFault`] in the stop at the end.
pub const STOP_PHASE: &str = "stopping the video pattern";

/// Why a stream on a controller stopped: the phase, the error's kind and what happened. Its text says
/// that the lasers were switched off and whether the video pattern was stopped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StreamFault {
    /// Where it happened: "configuring video-pattern mode", "presenting frame 2", "stopping", ...
    pub phase: String,
    /// The error's kind.
    pub kind: ErrorKind,
    /// What happened.
    pub message: String,
    /// The stop that followed failed too (the controller may still be showing, e.g. unplugged).
    pub stop_failed: Option<String>,
}

impl StreamFault {
    /// A fault of `kind` in `phase`.
    pub fn new(phase: impl Into<String>, kind: ErrorKind, message: impl std::fmt::Display) -> Self {
        StreamFault { phase: phase.into(), kind, message: message.to_string(), stop_failed: None }
    }

    fn of<E: rph_hal::Error + std::fmt::Display>(phase: impl Into<String>, e: E) -> Self {
        Self::new(phase, e.kind(), &e)
    }
}

impl std::fmt::Display for StreamFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.phase, self.message)?;
        match &self.stop_failed {
            None => write!(f, " (video pattern stopped, lasers switched off)"),
            Some(_) if self.phase == STOP_PHASE => {
                write!(f, " (lasers switched off; the video pattern may still be running)")
            }
            Some(e) => write!(f, " (lasers switched off; stopping the video pattern failed too: {e})"),
        }
    }
}

impl std::error::Error for StreamFault {}

/// A DLPC900 in video-pattern mode for the life of `run`: every laser off, [`Dlpc900::start_video_pattern`]
/// with `timings` (one video frame's LUT) and `period_us`, the lasers of the colours used armed at `power`,
/// `run`, then the pattern stopped (tried twice) and every laser off, on every path. The first error is
/// the one returned. On a DLPC900 the LUT's LED selects gate the lasers in hardware; `lasers` are what the
/// host drives on top (the mock lasers in `rph stream`).
pub fn video_pattern_session<T, B, L, R>(
    d: &mut Dlpc900<T, B>,
    lasers: &mut L,
    timings: &[FrameTiming],
    period_us: u32,
    power: [Permille; 3],
    run: impl FnOnce(&mut Dlpc900<T, B>) -> Result<R, StreamFault>,
) -> Result<R, StreamFault>
where
    T: Transport,
    T::Error: std::fmt::Display,
    B: AsMut<[u32]>,
    L: Laser,
    L::Error: std::fmt::Display,
{
    let r = (|| {
        lasers.all_off().map_err(|e| StreamFault::of("switching the lasers off", e))?;
        let mut used = [false; 3];
        for t in timings {
            used[t.colour.index()] = true;
        }
        for c in Colour::ALL {
            if used[c.index()] && lasers.channel_of(c).is_none() {
                return Err(StreamFault::new("arming", ErrorKind::InvalidArgument, format!("no laser lights {c:?}")));
            }
        }
        d.start_video_pattern(timings, period_us).map_err(|e| StreamFault::of("configuring video-pattern mode", e))?;
        for c in Colour::ALL {
            if let (true, Some(ch)) = (used[c.index()], lasers.channel_of(c)) {
                lasers.arm(ch).map_err(|e| StreamFault::of("arming the lasers", e))?;
                lasers.emit(ch, power[c.index()]).map_err(|e| StreamFault::of("arming the lasers", e))?;
            }
        }
        run(d)
    })();
    let stopped = match d.stop() {
        Ok(()) => Ok(()),
        Err(_) => d.stop().map_err(|e| StreamFault::of(STOP_PHASE, e)),
    };
    let off = lasers.all_off();
    match r {
        Ok(v) => {
            stopped.map_err(|f| StreamFault { stop_failed: Some(f.message.clone()), ..f })?;
            off.map_err(|e| StreamFault::of("switching the lasers off", e))?;
            Ok(v)
        }
        Err(mut f) => {
            f.stop_failed = stopped.err().map(|e| e.message);
            Err(f)
        }
    }
}

/// One frame of the stream, ready for an emulated controller: the quantised holograms (`FrameList`,
/// placed by `placement`) and the video frame packed from them (R, G, B bytes at the mirror size).
pub struct EmulatedFrame {
    /// Position in the sequence.
    pub index: usize,
    /// The quantised holograms at their own size.
    pub holo: FrameList,
    /// The packed 24-bit video frame.
    pub rgb: Vec<u8>,
}

impl EmulatedFrame {
    /// Packs `holo` placed at `placement` into the board's video frame.
    pub fn pack(index: usize, holo: FrameList, cfg: PlmConfig, placement: rph_hal::board::Placement) -> Self {
        let (w, h) = (cfg.mirror_width() as usize, cfg.mirror_height() as usize);
        let mut rgb = vec![0u8; 3 * w * h];
        {
            let seq = rph_hal::board::Placed::new(&holo, placement);
            let img = video::frame(cfg, &seq, 0, seq.frame_count());
            // Buffers sized from the configuration: the packing cannot refuse them.
            let _ = video::write_rgb(&img, &mut vec![0u32; w], &mut rgb);
        }
        EmulatedFrame { index, holo, rgb }
    }
}

/// Presents `frame` on the emulated controller's video port, checks that the phase frames it decodes
/// are the placed holograms level for level, and reads the controller's status (it must be running).
pub fn present_emulated(
    d: &mut Dlpc900<Emulator, Vec<u32>>,
    placement: rph_hal::board::Placement,
    frame: &EmulatedFrame,
) -> Result<(), StreamFault> {
    let cfg = *d.config();
    let k = frame.index;
    let shown = d
        .transport()
        .present_video_frame(cfg.mirror_width(), cfg.mirror_height(), &frame.rgb)
        .map_err(|e| StreamFault::new(format!("presenting frame {k}"), e.kind, e))?;
    let seq = rph_hal::board::Placed::new(&frame.holo, placement);
    if !crate::cli::slm_frames::decoded_equal(&shown, &seq, cfg.width, cfg.height) {
        return Err(StreamFault::new(
            format!("presenting frame {k}"),
            ErrorKind::Protocol,
            format!(
                "the emulator decoded different phase frames ({}) than were sent ({})",
                shown.len(),
                seq.frame_count()
            ),
        ));
    }
    match d.status() {
        Ok(SlmStatus::Running { .. }) => Ok(()),
        Ok(st) => Err(StreamFault::new(
            format!("status after frame {k}"),
            ErrorKind::InvalidState,
            format!("the controller is not running ({st:?})"),
        )),
        Err(e) => Err(StreamFault::of(format!("status after frame {k}"), e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_queue_drops_the_oldest_and_counts_it() {
        let q = FrameQueue::new(2);
        assert_eq!(q.try_take(), Take::Empty);
        for k in 0..5 {
            assert!(q.push(k));
        }
        assert_eq!(q.counts(), QueueCounts { produced: 5, dropped: 3 });
        assert_eq!(q.try_take(), Take::Frame(3));
        assert_eq!(q.wait_take(Duration::from_millis(1)), Take::Frame(4));
        assert_eq!(q.wait_take(Duration::from_millis(1)), Take::Empty);
        q.push(5);
        q.finish();
        assert_eq!(q.try_take(), Take::Frame(5));
        assert_eq!(q.try_take(), Take::Ended);
        // Closing drops what waits and refuses later frames.
        let q = FrameQueue::new(1);
        q.push(1);
        q.close();
        assert!(!q.push(2) && q.is_closed());
        assert_eq!(q.counts(), QueueCounts { produced: 1, dropped: 1 });
        assert_eq!(q.try_take(), Take::<i32>::Ended);
        assert_eq!(FrameQueue::<u8>::new(0).depth, 1);
    }

    #[test]
    fn the_paced_presenter_takes_frames_in_order() {
        // A producer that is slower than the ticks: every frame is presented, repeats in between.
        let q = FrameQueue::new(QUEUE_DEPTH);
        let mut seen = Vec::new();
        let c = std::thread::scope(|s| {
            s.spawn(|| {
                for k in 0..4 {
                    std::thread::sleep(Duration::from_millis(20));
                    q.push(k);
                }
                q.finish();
            });
            present_paced(&q, Duration::from_millis(2), |k| {
                seen.push(k);
                Ok::<(), ()>(())
            })
            .unwrap()
        });
        assert_eq!(seen, vec![0, 1, 2, 3]);
        assert_eq!(c.presented, 4);
        assert_eq!(q.counts(), QueueCounts { produced: 4, dropped: 0 });
        // All frames waiting before the presenter starts, depth 2: the first two are dropped.
        let q = FrameQueue::new(2);
        for k in 0..4 {
            q.push(k);
        }
        q.finish();
        let mut seen = Vec::new();
        let c = present_paced(&q, Duration::ZERO, |k| {
            seen.push(k);
            Ok::<(), ()>(())
        })
        .unwrap();
        assert_eq!((seen, c.presented, c.repeats), (vec![2, 3], 2, 0));
        assert_eq!(q.counts().produced, q.counts().dropped + c.presented);
        // An error of the presenter ends it; nothing produced: nothing presented.
        let q = FrameQueue::new(2);
        q.push(7);
        assert_eq!(present_paced(&q, Duration::ZERO, Err::<(), i32>), Err(7));
        let q = FrameQueue::<u8>::new(2);
        q.finish();
        assert_eq!(present_paced(&q, Duration::ZERO, |_| Ok::<(), ()>(())).unwrap().presented, 0);
        assert_eq!(rate(1, Duration::from_secs(1)), 0.0);
        assert_eq!(rate(3, Duration::from_secs(1)), 2.0);
    }
}
