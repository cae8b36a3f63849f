//! The simulation: components, resources, schedules and systems. No wgpu here.

pub mod components;
pub mod input;
pub mod materials;
pub mod physics;
pub mod schedule;
pub mod settings;
pub mod systems;
pub mod time;

use bevy_ecs::prelude::*;

pub use components::*;
pub use input::{Input, Key};
pub use materials::{MapSlot, MaterialDesc, MaterialMaps, Materials};
pub use schedule::{FixedUpdate, Startup, Update};
pub use settings::Settings;
pub use time::{FixedTime, Time};

/// How the simulation part of one frame went.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameSim {
    /// Fixed steps run this frame.
    pub fixed_steps: u32,
}

/// The world and its schedules; [`Game::frame`] advances it by one frame.
pub struct Game {
    /// All entities and resources.
    pub world: World,
    startup: Schedule,
    fixed: Schedule,
    update: Schedule,
    started: bool,
}

impl Game {
    /// A world holding `settings` and the default resources; spawn the scene into
    /// `world`, then call [`Game::frame`] (the first frame runs `Startup`).
    pub fn new(settings: Settings) -> Self {
        let mut world = World::default();
        world.insert_resource(FixedTime::from_hz(settings.fixed_hz as f64));
        world.insert_resource(settings);
        world.insert_resource(Time::default());
        world.insert_resource(Input::default());
        world.insert_resource(Materials::default());
        physics::colliders::init_colliders(&mut world);
        systems::physics::init_triggers(&mut world);
        let (startup, fixed, update) = schedule::build_schedules();
        Self {
            world,
            startup,
            fixed,
            update,
            started: false,
        }
    }

    /// Runs one frame of `dt` seconds: `Startup` once, then the due `FixedUpdate`
    /// steps, then `Update`. Input must already be in the [`Input`] resource.
    pub fn frame(&mut self, dt: f64) -> FrameSim {
        // Last frame's removals have been extracted by now. Removal messages survive two
        // of these calls, fewer than the frames between two fixed steps can be, so the
        // physics does not read them: it observes `Hitbox` removal as it happens.
        self.world.clear_trackers();
        // Messages live two frames, so readers in either schedule see each once.
        self.world
            .resource_mut::<Messages<systems::physics::TriggerEntered>>()
            .update();
        self.world
            .resource_mut::<Messages<systems::physics::TriggerExited>>()
            .update();
        if !self.started {
            self.startup.run(&mut self.world);
            self.started = true;
        }
        let hz = self.world.resource::<Settings>().fixed_hz as f64;
        let mut clock = *self.world.resource::<FixedTime>();
        if (1.0 / clock.step - hz).abs() > 1e-6 {
            let rebuilt = FixedTime::from_hz(hz);
            clock.step = rebuilt.step;
        }
        let steps = clock.advance(dt);
        self.world.insert_resource(clock);
        for _ in 0..steps {
            self.advance_time(clock.step);
            self.fixed.run(&mut self.world);
            self.world.resource_mut::<Input>().consume_fixed_presses();
        }
        // Update sees the frame's time, but never a spike longer than the backlog cap.
        let frame_dt = if dt.is_finite() {
            dt.clamp(0.0, clock.max_backlog)
        } else {
            0.0
        };
        self.world.resource_mut::<Time>().delta = frame_dt as f32;
        self.update.run(&mut self.world);
        self.world.resource_mut::<Input>().clear_frame_events();
        FrameSim { fixed_steps: steps }
    }

    fn advance_time(&mut self, step: f64) {
        let mut time = self.world.resource_mut::<Time>();
        time.delta = step as f32;
        time.elapsed += step;
    }

    /// The input resource, for feeding events before [`Game::frame`].
    pub fn input_mut(&mut self) -> Mut<'_, Input> {
        self.world.resource_mut::<Input>()
    }

    /// The player entity's physics state, if there is a player.
    pub fn player_state(&mut self) -> Option<(Body, Velocity, Grounded, Look)> {
        let mut query = self
            .world
            .query_filtered::<(&Body, &Velocity, &Grounded, &Look), With<Player>>();
        query
            .iter(&self.world)
            .next()
            .map(|(b, v, g, l)| (*b, *v, *g, *l))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// A player in empty space without gravity: only walking moves it.
    fn game_with_player() -> Game {
        let mut game = Game::new(Settings {
            gravity: 0.0,
            ..Settings::default()
        });
        game.world.spawn(crate::scene::player_bundle(
            Vec3::new(0.0, 0.0, 5.0),
            0.0,
            0.0,
        ));
        game
    }

    #[test]
    fn frames_run_startup_fixed_and_update() {
        let mut game = game_with_player();
        game.input_mut().press(Key::W);
        let sim = game.frame(0.25);
        assert_eq!(sim.fixed_steps, 16, "250 ms at 64 Hz");
        let (body, ..) = game.player_state().unwrap();
        // Startup put the player at z = 5, then 16 steps of 4 m/s · 1/64 s walk to −Z.
        assert!(
            (body.position.z - 4.0).abs() < 1e-5,
            "got {}",
            body.position
        );
        assert!((game.world.resource::<Time>().elapsed - 0.25).abs() < 1e-12);
    }

    #[test]
    fn spike_does_not_fast_forward() {
        let mut game = game_with_player();
        game.input_mut().press(Key::W);
        let sim = game.frame(1.0);
        assert_eq!(sim.fixed_steps, 16, "a 1 s spike runs only the 250 ms cap");
        assert!(game.world.resource::<Time>().delta <= 0.25);
    }

    #[test]
    fn fixed_rate_follows_settings() {
        let mut game = game_with_player();
        game.world.resource_mut::<Settings>().fixed_hz = 240.0;
        assert_eq!(game.frame(0.1).fixed_steps, 24);
    }
}
