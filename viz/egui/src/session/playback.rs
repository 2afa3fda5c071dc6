//! Playback: one step every 1/speed seconds of the clock the caller passes in (egui's input time
//! in the window, any number in the tests), so the schedule is testable without a window.

#[derive(Clone, Debug)]
pub struct Playback {
    pub playing: bool,
    /// Steps per second.
    pub speed: f32,
    next_due: Option<f64>,
}

impl Default for Playback {
    fn default() -> Self {
        Playback { playing: false, speed: 4.0, next_due: None }
    }
}

/// The slowest and fastest speeds the toolbar offers (steps per second).
pub const SPEEDS: std::ops::RangeInclusive<f32> = 0.5..=60.0;

impl Playback {
    pub fn set_playing(&mut self, playing: bool) {
        self.playing = playing;
        self.next_due = None;
    }

    pub fn set_speed(&mut self, speed: f32) {
        self.speed = if speed.is_finite() { speed.clamp(*SPEEDS.start(), *SPEEDS.end()) } else { 4.0 };
    }

    /// Whether a step is due at time `now` (seconds): the first one a period after playing starts,
    /// then one per period; after a late frame at most one step catches up, never a burst.
    pub fn due(&mut self, now: f64) -> bool {
        if !self.playing {
            return false;
        }
        let period = 1.0 / self.speed.max(0.1) as f64;
        let due = *self.next_due.get_or_insert(now + period);
        if now < due {
            return false;
        }
        self.next_due = Some(due.max(now - period) + period);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_per_period_and_no_burst_after_a_late_frame() {
        let mut p = Playback::default();
        p.set_speed(2.0);
        assert!(!p.due(0.0), "stopped: never due");
        p.set_playing(true);
        assert!(!p.due(0.0), "the first step comes a period after starting");
        assert!(!p.due(0.49));
        assert!(p.due(0.5));
        assert!(!p.due(0.6));
        assert!(p.due(1.0));
        // A frame 10 s late takes one step and one catch-up step, then the schedule resumes.
        assert!(p.due(11.0));
        assert!(p.due(11.05));
        assert!(!p.due(11.1));
        assert!(p.due(11.5));
        p.set_speed(f32::NAN);
        assert_eq!(p.speed, 4.0);
        p.set_speed(1e9);
        assert_eq!(p.speed, 60.0);
    }
}
