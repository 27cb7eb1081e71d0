//! When the editor draws a frame: an idle editor draws nothing and costs nothing.
//!
//! A frame is drawn for input and window events (and a short tail after them, so a click's
//! effect and egui's second layout pass show), while something runs (play mode, a scene
//! loading, a trace being recorded, a `--frames` run), when egui asks (an animation, a tooltip
//! after its delay, a text cursor's blink), and at deadlines the editor sets itself (an
//! autosave, a throttled refresh of a panel).

use std::time::{Duration, Instant};

/// How often the shadow-map and graph panels refresh at most while things change (each
/// refresh draws the frame's maps or plan a second time).
pub(crate) const PANEL_REFRESH: Duration = Duration::from_millis(500);

/// Frames drawn after the last event: egui may need a second pass to settle a layout, and a
/// shadow-map capture is read back two frames after it is requested.
pub(crate) const TAIL_FRAMES: u32 = 3;

/// What decides the next frame.
#[derive(Debug, Default)]
pub(crate) struct Redraw {
    /// Frames still to draw after the last event.
    tail: u32,
    /// The earliest deadline a frame is wanted at.
    at: Option<Instant>,
}

impl Redraw {
    /// An event that changes what the window shows (input, a resize, an expose).
    pub(crate) fn event(&mut self) {
        self.tail = TAIL_FRAMES;
    }

    /// A frame is wanted at `when` (now or later).
    pub(crate) fn at(&mut self, when: Instant) {
        self.at = Some(self.at.map_or(when, |t| t.min(when)));
    }

    /// A frame was drawn at `now`; egui asks for the next one after `egui_delay`
    /// (`Duration::MAX`: not at all).
    pub(crate) fn drawn(&mut self, now: Instant, egui_delay: Duration) {
        self.tail = self.tail.saturating_sub(1);
        if self.at.is_some_and(|t| t <= now) {
            self.at = None;
        }
        if egui_delay.is_zero() {
            self.tail = self.tail.max(1);
        } else if let Some(when) = now.checked_add(egui_delay) {
            self.at(when);
        }
    }

    /// Whether a frame is due at `now`, given whether something runs that needs every frame.
    pub(crate) fn due(&self, now: Instant, continuous: bool) -> bool {
        continuous || self.tail > 0 || self.at.is_some_and(|t| t <= now)
    }

    /// The deadline to sleep until when no frame is due (`None`: until an event).
    pub(crate) fn deadline(&self) -> Option<Instant> {
        self.at
    }
}

/// A refresh that must follow changes, but at most once per `period`: due when something changed
/// since the last refresh and the period has passed; otherwise it names when it will be due, so
/// the last change is never left unshown.
#[derive(Debug)]
pub(crate) struct Throttle {
    period: Duration,
    last: Option<Instant>,
    changed: bool,
}

impl Throttle {
    /// A refresh at most every `period`, due at once the first time.
    pub(crate) fn new(period: Duration) -> Self {
        Self { period, last: None, changed: true }
    }

    /// Something the refresh shows may have changed.
    pub(crate) fn change(&mut self) {
        self.changed = true;
    }

    /// `Ok(())` (and the refresh counts as done) if it is due at `now`; `Err(Some(t))` if it
    /// will be due at `t`; `Err(None)` if nothing changed.
    pub(crate) fn take(&mut self, now: Instant) -> Result<(), Option<Instant>> {
        if !self.changed {
            return Err(None);
        }
        match self.last.map(|t| t + self.period) {
            Some(next) if next > now => Err(Some(next)),
            _ => {
                self.last = Some(now);
                self.changed = false;
                Ok(())
            }
        }
    }
}

/// What an idle editor cost over a measured stretch (`coal bench editor`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdleFigure {
    /// Wall seconds measured.
    pub seconds: f64,
    /// Process CPU time over wall time, in percent of one core (all threads together).
    pub cpu_percent: f64,
    /// Frames drawn meanwhile.
    pub frames: u32,
}

/// `coal bench editor`'s idle measurement: it waits until nothing is left to draw after the
/// timed frames, then measures the process's CPU time over the asked length.
#[derive(Debug)]
pub(crate) enum IdleBench {
    /// Waiting for the last frames to drain; measures this long once they have.
    Settling(Duration),
    /// Measuring since `start`: the CPU time and frame count then.
    Measuring { start: Instant, length: Duration, cpu: Duration, frames: u32 },
    /// Done.
    Done(IdleFigure),
    /// The process has no CPU clock to read.
    Unavailable,
}

impl IdleBench {
    /// Advances at `now`, when a frame is `due` and `frames` have been drawn in all; true once
    /// the measurement is over.
    pub(crate) fn step(&mut self, now: Instant, due: bool, frames: u32) -> bool {
        match *self {
            IdleBench::Settling(length) if !due => {
                *self = match coal_vk::context::process_cpu_time() {
                    Some(cpu) => IdleBench::Measuring { start: now, length, cpu, frames },
                    None => IdleBench::Unavailable,
                };
            }
            IdleBench::Measuring { start, length, cpu: before, frames: first } if now >= start + length => {
                let cpu =
                    coal_vk::context::process_cpu_time().map_or(Duration::ZERO, |c| c.saturating_sub(before));
                let seconds = (now - start).as_secs_f64();
                let cpu_percent = 100.0 * cpu.as_secs_f64() / seconds.max(1e-9);
                *self = IdleBench::Done(IdleFigure { seconds, cpu_percent, frames: frames - first });
            }
            _ => {}
        }
        matches!(self, IdleBench::Done(_) | IdleBench::Unavailable)
    }

    /// When the measurement under way ends.
    pub(crate) fn end(&self) -> Option<Instant> {
        match *self {
            IdleBench::Measuring { start, length, .. } => Some(start + length),
            _ => None,
        }
    }

    /// The figure, once measured.
    pub(crate) fn figure(&self) -> Option<IdleFigure> {
        match *self {
            IdleBench::Done(figure) => Some(figure),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_event_draws_the_tail_and_then_nothing() {
        let (mut r, now) = (Redraw::default(), Instant::now());
        assert!(!r.due(now, false), "idle from the start");
        r.event();
        let mut frames = 0;
        while r.due(now, false) {
            r.drawn(now, Duration::MAX);
            frames += 1;
        }
        assert_eq!(frames, TAIL_FRAMES);
        assert_eq!(r.deadline(), None, "then it sleeps until the next event");
        assert!(r.due(now, true), "a running scene draws every frame");
    }

    #[test]
    fn egui_repaints_now_or_at_its_delay() {
        let (mut r, now) = (Redraw::default(), Instant::now());
        r.drawn(now, Duration::ZERO);
        assert!(r.due(now, false));
        r.drawn(now, Duration::from_millis(500));
        assert!(!r.due(now, false));
        assert_eq!(r.deadline(), Some(now + Duration::from_millis(500)));
        let later = now + Duration::from_millis(500);
        assert!(r.due(later, false));
        r.drawn(later, Duration::MAX);
        assert_eq!(r.deadline(), None);
    }

    #[test]
    fn a_throttle_follows_the_last_change_and_then_rests() {
        let (mut t, now) = (Throttle::new(Duration::from_millis(500)), Instant::now());
        assert_eq!(t.take(now), Ok(()));
        assert_eq!(t.take(now), Err(None), "nothing changed");
        t.change();
        let soon = now + Duration::from_millis(100);
        assert_eq!(t.take(soon), Err(Some(now + Duration::from_millis(500))), "too soon: names when");
        assert_eq!(t.take(now + Duration::from_millis(500)), Ok(()));
        assert_eq!(t.take(now + Duration::from_secs(9)), Err(None));
    }
}
