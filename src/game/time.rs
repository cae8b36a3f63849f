//! Frame time and the fixed-step accumulator that drives `FixedUpdate`.

use bevy_ecs::prelude::*;

/// Time of the current schedule run: in `Update` the frame's, in `FixedUpdate` the step's.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct Time {
    /// Seconds covered by this run (the frame delta, or the fixed step).
    pub delta: f32,
    /// Seconds of simulated time since start.
    pub elapsed: f64,
}

/// Fixed-step clock: accumulates frame time and hands out whole steps.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct FixedTime {
    /// Length of one step, seconds (1/64 by default).
    pub step: f64,
    /// Most of one frame's time counted; the rest is dropped so a stall (debugger,
    /// window drag, 1 s spike) never makes the game fast-forward.
    pub max_backlog: f64,
    /// Unconsumed time, always in `[0, step)` after [`FixedTime::advance`].
    pub accumulator: f64,
    /// Total backlog dropped so far, seconds (reported so a capped spike is visible).
    pub dropped: f64,
}

impl Default for FixedTime {
    fn default() -> Self {
        Self::from_hz(64.0)
    }
}

impl FixedTime {
    /// Default cap on the time one frame counts, seconds.
    pub const MAX_BACKLOG: f64 = 0.25;

    /// A clock stepping at `hz` (clamped to 1..=1000 Hz; non-finite means 64 Hz).
    pub fn from_hz(hz: f64) -> Self {
        let hz = if hz.is_finite() {
            hz.clamp(1.0, 1000.0)
        } else {
            64.0
        };
        Self {
            step: 1.0 / hz,
            max_backlog: Self::MAX_BACKLOG,
            accumulator: 0.0,
            dropped: 0.0,
        }
    }

    /// Adds a frame's `dt` and returns how many fixed steps to run now.
    ///
    /// Negative, NaN or infinite `dt` count as no time. At most `max_backlog` seconds of
    /// one frame count, the rest is dropped: a stall never fast-forwards the game by
    /// more than that, at any rate. Below 4 Hz a step is longer than the cap, so a
    /// stall's frames each bring the next step a quarter second closer instead of each
    /// running one.
    pub fn advance(&mut self, dt: f64) -> u32 {
        let dt = if dt.is_finite() && dt > 0.0 { dt } else { 0.0 };
        let counted = dt.min(self.max_backlog);
        self.dropped += dt - counted;
        // Keep the sub-step remainder so phase is preserved; drop whole steps.
        self.accumulator += counted;
        // A tiny epsilon so 1/60 s frames at a 1/60 s step do not alternate 0/2 steps
        // from rounding.
        let steps = ((self.accumulator + 1e-9) / self.step).floor();
        self.accumulator = (self.accumulator - steps * self.step).max(0.0);
        steps as u32
    }

    /// How far the clock is into the next step, in `[0, 1)`: for interpolating rendering.
    pub fn overstep_fraction(&self) -> f32 {
        (self.accumulator / self.step).clamp(0.0, 1.0) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_add_up_over_many_frames() {
        let mut clock = FixedTime::from_hz(64.0);
        let total: u32 = (0..600).map(|_| clock.advance(1.0 / 60.0)).sum();
        assert_eq!(total, 640, "10 s at 60 fps must give 640 steps at 64 Hz");
    }

    #[test]
    fn equal_rates_give_one_step_per_frame() {
        let mut clock = FixedTime::from_hz(60.0);
        for frame in 0..1000 {
            assert_eq!(
                clock.advance(1.0 / 60.0),
                1,
                "frame {frame}: rounding jitter"
            );
        }
    }

    #[test]
    fn spike_is_capped_at_backlog() {
        let mut clock = FixedTime::from_hz(64.0);
        let steps = clock.advance(1.0);
        assert_eq!(steps, 16, "250 ms at 64 Hz is 16 steps");
        assert!((clock.dropped - 0.75).abs() < 1e-9, "the rest is dropped");
        assert_eq!(clock.advance(0.0), 0, "dropped time never comes back");
    }

    #[test]
    fn the_backlog_cap_holds_at_every_rate() {
        for hz in [1.0, 2.0, 3.0, 3.9, 4.0, 10.0, 64.0, 240.0, 1000.0] {
            let mut clock = FixedTime::from_hz(hz);
            let (mut simulated, mut counted) = (0.0, 0.0);
            // Stalls, ordinary frames and spikes in a fixed, varied order.
            for dt in [10.0, 0.016, 5.0, 0.3, 0.25, 0.1, 1.0, 0.016, 0.004, 7.0].repeat(20) {
                let before = clock.accumulator;
                let steps = clock.advance(dt);
                let ran = f64::from(steps) * clock.step;
                assert!(
                    ran <= before + dt.min(FixedTime::MAX_BACKLOG) + 1e-9,
                    "{hz} Hz: a {dt} s frame ran {ran} s"
                );
                simulated += ran;
                counted += dt.min(FixedTime::MAX_BACKLOG);
            }
            assert!(
                simulated <= counted + 1e-9 && simulated > counted - clock.step - 1e-9,
                "{hz} Hz: {simulated} s simulated for {counted} s counted"
            );
        }
    }

    #[test]
    fn a_long_stall_at_one_hz_runs_one_step_per_four_frames() {
        let mut clock = FixedTime::from_hz(1.0);
        let steps: Vec<u32> = (0..8).map(|_| clock.advance(10.0)).collect();
        assert_eq!(steps, [0, 0, 0, 1, 0, 0, 0, 1]);
    }

    #[test]
    fn bad_dt_counts_as_zero() {
        let mut clock = FixedTime::from_hz(64.0);
        for dt in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0, 0.0] {
            assert_eq!(clock.advance(dt), 0, "dt {dt}");
        }
        assert_eq!(clock.accumulator, 0.0);
        assert!(clock.overstep_fraction().is_finite());
    }

    #[test]
    fn bad_rates_are_clamped() {
        assert_eq!(FixedTime::from_hz(f64::NAN).step, 1.0 / 64.0);
        assert_eq!(FixedTime::from_hz(0.0).step, 1.0);
        assert_eq!(FixedTime::from_hz(1e9).step, 1.0 / 1000.0);
    }
}
