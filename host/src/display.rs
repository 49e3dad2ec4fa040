//! The video output for a DLPC900 in video-pattern mode: a borderless full-screen window on one display
//! output, at the board's mirror resolution, presenting packed 24-bit frames (`rph_hal::dlpc900::video`,
//! the same bit-plane packing as the USB uploads) one after the other, with the frame timing measured.
//!
//! winit (X11 backend) makes the window, softbuffer copies the frames into it without any scaling. The
//! output must already run at the board's resolution: a frame scaled by the window system would mix bit
//! planes, so any other size is refused. Wayland without XWayland is not supported (the X11 backend only).
//!
//! [`show_frames`] cycles a fixed list of frames (`rph show`); [`show_source`] asks a source for the next
//! frame at every redraw, so frames can be shown as they are produced (`rph stream`). One event loop for both.

use std::num::NonZeroU32;
use std::rc::Rc;
use std::sync::Arc;
use std::time::{Duration, Instant};

use rph_hal::dlpc900::erle::Image24;
use rph_hal::dlpc900::planes::pixel_to_video;
use rph_hal::dlpc900::video;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::monitor::MonitorHandle;
use winit::platform::x11::EventLoopBuilderExtX11;
use winit::window::{Fullscreen, Window, WindowId};

/// Why the window could not show the frames.
#[derive(Debug, thiserror::Error)]
pub enum DisplayError {
    /// No frame, or frames of different sizes.
    #[error("frames: {0}")]
    Frames(&'static str),
    /// The window system is missing or refused something.
    #[error("window system: {0}")]
    Window(String),
    /// No output of that name (the names that exist are listed).
    #[error("no display output named {name:?}; outputs: {known}")]
    NoOutput {
        /// Asked for.
        name: String,
        /// What there is.
        known: String,
    },
    /// The output does not run at the frame size.
    #[error(
        "output {name} is {got_w} x {got_h}; the board's frames are {want_w} x {want_h} (set the output's mode first)"
    )]
    WrongSize {
        /// Output name.
        name: String,
        /// Its size.
        got_w: u32,
        /// Its size.
        got_h: u32,
        /// The frames'.
        want_w: u32,
        /// The frames'.
        want_h: u32,
    },
}

/// One frame ready for the window: `width × height` words `0x00RRGGBB`, rows top first.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WindowFrame {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// The pixels.
    pub pixels: Vec<u32>,
}

impl WindowFrame {
    /// Pack `img` (a `video::frame`: 24 phase frames in one mirror image) with the video port's channel
    /// mapping, through `video::write_with`, the packing the uploads use.
    pub fn pack<I: Image24 + ?Sized>(img: &I) -> Self {
        let (w, h) = (img.width() as usize, img.height() as usize);
        let mut bytes = vec![0u8; 4 * w * h];
        video::write_with(img, &mut vec![0u32; w], &mut bytes, 4 * w, 4, |word, px| {
            let [r, g, b] = pixel_to_video(word);
            px.copy_from_slice(&(((r as u32) << 16) | ((g as u32) << 8) | b as u32).to_le_bytes());
        })
        .expect("buffers sized from the image");
        let pixels = bytes.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        Self { width: w as u32, height: h as u32, pixels }
    }
}

/// What the window did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameStats {
    /// Frames presented.
    pub presented: u64,
    /// From the first present to the last.
    pub elapsed: Duration,
    /// Shortest, mean and longest time between presents.
    pub min_interval: Duration,
    /// Mean time between presents.
    pub mean_interval: Duration,
    /// Longest time between presents.
    pub max_interval: Duration,
    /// The output shown on.
    pub output: String,
}

impl FrameStats {
    /// Presents per second over the run.
    pub fn fps(&self) -> f64 {
        if self.presented < 2 || self.elapsed.is_zero() {
            0.0
        } else {
            (self.presented - 1) as f64 / self.elapsed.as_secs_f64()
        }
    }
}

/// The one line `rph show` and `rph stream` print after a video output: presents, rate and intervals.
impl std::fmt::Display for FrameStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        write!(
            f,
            "video output {}: {} presents in {:.3} s ({:.2} per second); interval min {:.3} ms, mean {:.3} ms, max \
             {:.3} ms",
            self.output,
            self.presented,
            self.elapsed.as_secs_f64(),
            self.fps(),
            ms(self.min_interval),
            ms(self.mean_interval),
            ms(self.max_interval)
        )
    }
}

/// Where and how long to show.
#[derive(Clone, Debug, Default)]
pub struct WindowOptions {
    /// Output (monitor) name; the primary output when `None`.
    pub output: Option<String>,
    /// Stop after this long; `None` runs until the window is closed or Esc is pressed.
    pub hold: Option<Duration>,
}

/// What a frame source gives the window at a redraw.
#[derive(Debug)]
pub enum Next {
    /// A new frame: present it (it stays up until the next one).
    Frame(Arc<WindowFrame>),
    /// Present the frame that is up again.
    Same,
    /// Nothing to present yet (no frame has been given): ask again at the next redraw. The source should
    /// wait a little before answering this, so that the loop does not spin.
    Wait,
    /// Stop: close the window and return.
    End,
}

struct App<'a> {
    size: (u32, u32),
    source: Box<dyn FnMut() -> Next + 'a>,
    current: Option<Arc<WindowFrame>>,
    opts: WindowOptions,
    window: Option<Rc<Window>>,
    surface: Option<softbuffer::Surface<Rc<Window>, Rc<Window>>>,
    first: Option<Instant>,
    last: Option<Instant>,
    stats: FrameStats,
    error: Option<DisplayError>,
}

fn monitor_name(m: &MonitorHandle) -> String {
    m.name().unwrap_or_else(|| "(unnamed)".into())
}

impl App<'_> {
    fn open(&mut self, el: &ActiveEventLoop) -> Result<(), DisplayError> {
        let (w, h) = self.size;
        let monitor = match &self.opts.output {
            Some(name) => {
                el.available_monitors().find(|m| m.name().as_deref() == Some(name.as_str())).ok_or_else(|| {
                    let known: Vec<String> = el.available_monitors().map(|m| monitor_name(&m)).collect();
                    DisplayError::NoOutput { name: name.clone(), known: known.join(", ") }
                })?
            }
            None => el
                .primary_monitor()
                .or_else(|| el.available_monitors().next())
                .ok_or_else(|| DisplayError::Window("no display output".into()))?,
        };
        let size = monitor.size();
        if (size.width, size.height) != (w, h) {
            return Err(DisplayError::WrongSize {
                name: monitor_name(&monitor),
                got_w: size.width,
                got_h: size.height,
                want_w: w,
                want_h: h,
            });
        }
        self.stats.output = monitor_name(&monitor);
        let attrs = Window::default_attributes()
            .with_title("rph")
            .with_decorations(false)
            .with_resizable(false)
            .with_inner_size(PhysicalSize::new(w, h))
            .with_position(monitor.position())
            .with_fullscreen(Some(Fullscreen::Borderless(Some(monitor))));
        let window = Rc::new(el.create_window(attrs).map_err(|e| DisplayError::Window(e.to_string()))?);
        let context = softbuffer::Context::new(window.clone()).map_err(|e| DisplayError::Window(e.to_string()))?;
        let mut surface =
            softbuffer::Surface::new(&context, window.clone()).map_err(|e| DisplayError::Window(e.to_string()))?;
        let nz = |v: u32| NonZeroU32::new(v).ok_or(DisplayError::Frames("empty frame"));
        surface.resize(nz(w)?, nz(h)?).map_err(|e| DisplayError::Window(e.to_string()))?;
        window.request_redraw();
        self.window = Some(window);
        self.surface = Some(surface);
        Ok(())
    }

    fn draw(&mut self) -> Result<bool, DisplayError> {
        let Some(surface) = self.surface.as_mut() else { return Ok(true) };
        match (self.source)() {
            Next::Frame(f) => {
                if (f.width, f.height) != self.size || f.pixels.len() != (f.width * f.height) as usize {
                    return Err(DisplayError::Frames("frames of different sizes"));
                }
                self.current = Some(f);
            }
            Next::Same => {}
            Next::Wait => return Ok(true),
            Next::End => return Ok(false),
        }
        let Some(frame) = self.current.as_deref() else { return Ok(true) };
        let mut buffer = surface.buffer_mut().map_err(|e| DisplayError::Window(e.to_string()))?;
        if buffer.len() != frame.pixels.len() {
            return Err(DisplayError::Window(format!(
                "the window's buffer holds {} pixels, the frame {}",
                buffer.len(),
                frame.pixels.len()
            )));
        }
        buffer.copy_from_slice(&frame.pixels);
        buffer.present().map_err(|e| DisplayError::Window(e.to_string()))?;
        let now = Instant::now();
        if let Some(last) = self.last {
            let dt = now - last;
            let s = &mut self.stats;
            s.min_interval = if s.presented == 1 { dt } else { s.min_interval.min(dt) };
            s.max_interval = s.max_interval.max(dt);
        }
        let first = *self.first.get_or_insert(now);
        self.last = Some(now);
        self.stats.presented += 1;
        self.stats.elapsed = now - first;
        if self.stats.presented > 1 {
            self.stats.mean_interval = self.stats.elapsed / (self.stats.presented - 1) as u32;
        }
        Ok(self.opts.hold.is_none_or(|h| now - first < h))
    }
}

impl ApplicationHandler for App<'_> {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.window.is_none()
            && let Err(e) = self.open(el)
        {
            self.error = Some(e);
            el.exit();
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => el.exit(),
            WindowEvent::KeyboardInput { event, .. }
                if event.state == ElementState::Pressed && event.logical_key == Key::Named(NamedKey::Escape) =>
            {
                el.exit()
            }
            WindowEvent::RedrawRequested => match self.draw() {
                Ok(true) => {
                    if let Some(w) = &self.window {
                        w.request_redraw();
                    }
                }
                Ok(false) => el.exit(),
                Err(e) => {
                    self.error = Some(e);
                    el.exit();
                }
            },
            _ => {}
        }
    }
}

/// Show `frames` one after the other (cycling) in a borderless full-screen window until `opts.hold` has
/// passed or the window is closed; returns the frame timing. One call per process (winit's rule).
pub fn show_frames(frames: Vec<WindowFrame>, opts: WindowOptions) -> Result<FrameStats, DisplayError> {
    let first = frames.first().ok_or(DisplayError::Frames("no frame to show"))?;
    let size = (first.width, first.height);
    if frames.iter().any(|f| (f.width, f.height) != size || f.pixels.len() != (f.width * f.height) as usize) {
        return Err(DisplayError::Frames("frames of different sizes"));
    }
    let frames: Vec<Arc<WindowFrame>> = frames.into_iter().map(Arc::new).collect();
    let mut next = 0usize;
    let cycle = move || {
        let f =
            if frames.len() == 1 && next > 0 { Next::Same } else { Next::Frame(frames[next % frames.len()].clone()) };
        next += 1;
        f
    };
    show_source(size, cycle, opts)
}

/// Show what `source` gives at each redraw (see [`Next`]) in a borderless full-screen window of `size`
/// (width, height) until the source says [`Next::End`], `opts.hold` has passed since the first present,
/// or the window is closed; returns the frame timing. One call per process (winit's rule).
pub fn show_source<'a>(
    size: (u32, u32),
    source: impl FnMut() -> Next + 'a,
    opts: WindowOptions,
) -> Result<FrameStats, DisplayError> {
    if size.0 == 0 || size.1 == 0 {
        return Err(DisplayError::Frames("empty frame"));
    }
    let mut builder = EventLoop::builder();
    builder.with_any_thread(true);
    let event_loop = builder.build().map_err(|e| DisplayError::Window(e.to_string()))?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App {
        size,
        source: Box::new(source),
        current: None,
        opts,
        window: None,
        surface: None,
        first: None,
        last: None,
        stats: FrameStats::default(),
        error: None,
    };
    event_loop.run_app(&mut app).map_err(|e| DisplayError::Window(e.to_string()))?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(app.stats),
    }
}
