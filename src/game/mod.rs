//! The simulation: components, resources, schedules and systems. No wgpu here.

pub mod components;
pub mod input;
pub mod materials;
pub mod physics;
pub mod player;
pub mod record;
pub mod schedule;
pub mod settings;
pub mod systems;
pub mod time;

use bevy_ecs::message::{MessageRegistry, ShouldUpdateMessages};
use bevy_ecs::prelude::*;

pub use components::*;
pub use input::{Input, Key};
pub use materials::{MapSlot, MaterialDesc, MaterialMaps, Materials};
pub use player::player_bundle;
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
    schedules: schedule::Schedules,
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
        // No swap before the first fixed step either (Bevy's default swaps every frame
        // until one signals): a message sent then must wait for a step to read it.
        world.resource_mut::<MessageRegistry>().should_update = ShouldUpdateMessages::Waiting;
        Self {
            world,
            schedules: schedule::build_schedules(),
            started: false,
        }
    }

    /// Runs `Startup` if it has not run yet (the first [`Game::frame`] does), so state
    /// put into the world after it (a recording's start) is not undone by it.
    pub fn start(&mut self) {
        if !self.started {
            self.schedules.startup.run(&mut self.world);
            self.started = true;
        }
    }

    /// Runs one frame of `dt` seconds: `First`, `Startup` once, then the due
    /// `FixedUpdate` steps, then `Update`. Input must already be in the [`Input`] resource.
    pub fn frame(&mut self, dt: f64) -> FrameSim {
        // Last frame's removals have been extracted by now. Removal messages survive two
        // of these calls, fewer than the frames between two fixed steps can be, so the
        // physics does not read them: it observes `Hitbox` removal as it happens.
        self.world.clear_trackers();
        // Swaps the message buffers if a fixed step ran since the last swap; why this
        // reaches readers in both schedules: `schedule::build_schedules`.
        self.schedules.first.run(&mut self.world);
        self.start();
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
            self.schedules.fixed.run(&mut self.world);
            self.world.resource_mut::<Input>().consume_fixed_presses();
        }
        // Update sees the frame's time, but never a spike longer than the backlog cap.
        let frame_dt = if dt.is_finite() {
            dt.clamp(0.0, clock.max_backlog)
        } else {
            0.0
        };
        self.world.resource_mut::<Time>().delta = frame_dt as f32;
        self.schedules.update.run(&mut self.world);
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
        game.world
            .spawn(player_bundle(Vec3::new(0.0, 0.0, 5.0), 0.0, 0.0));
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

    /// Every trigger message a reader in schedule `S` saw, in order.
    #[derive(Resource)]
    struct Seen<S: Send + Sync + 'static> {
        entered: Vec<(Entity, Entity)>,
        exited: Vec<(Entity, Entity)>,
        schedule: std::marker::PhantomData<S>,
    }

    impl<S: Send + Sync + 'static> Default for Seen<S> {
        fn default() -> Self {
            Self {
                entered: Vec::new(),
                exited: Vec::new(),
                schedule: std::marker::PhantomData,
            }
        }
    }

    fn read_triggers<S: Send + Sync + 'static>(
        mut entered: MessageReader<systems::physics::TriggerEntered>,
        mut exited: MessageReader<systems::physics::TriggerExited>,
        mut seen: ResMut<Seen<S>>,
    ) {
        let seen = &mut *seen;
        seen.entered
            .extend(entered.read().map(|m| (m.trigger, m.body)));
        seen.exited
            .extend(exited.read().map(|m| (m.trigger, m.body)));
    }

    #[test]
    fn trigger_messages_reach_fixed_and_update_readers_once_at_any_frame_rate() {
        // 240 fps runs most frames without a fixed step, 10 fps six steps a frame.
        for fps in [240.0, 10.0] {
            let mut game = game_with_player();
            let player = game.world.query::<(Entity, &Player)>().single(&game.world);
            let player = player.unwrap().0;
            // Three zones on the walk from z = 5 to −5, each entered and left.
            let zones: Vec<Entity> = [3.0, 0.0, -3.0]
                .map(|z| {
                    let hitbox = Hitbox {
                        scale: Vec3::ONE,
                        solid: false,
                    };
                    let at = Transform::from_translation(Vec3::new(0.0, 0.5, z));
                    game.world.spawn((at, hitbox)).id()
                })
                .into();
            struct InFixed;
            struct InUpdate;
            game.world.init_resource::<Seen<InFixed>>();
            game.world.init_resource::<Seen<InUpdate>>();
            // Before the writer: this reader sees a step's messages only the step after.
            let fixed = read_triggers::<InFixed>.before(schedule::FixedSystems::Physics);
            game.schedules.fixed.add_systems(fixed);
            game.schedules.update.add_systems(read_triggers::<InUpdate>);
            game.input_mut().press(Key::W);
            for _ in 0..(2.6 * fps) as usize {
                game.frame(1.0 / fps);
            }
            let (body, ..) = game.player_state().unwrap();
            assert!(body.position.z < -4.0, "{fps} fps: walked past: {body:?}");
            // One more step for the fixed reader to see the last exit.
            game.frame(1.0 / 64.0);
            let expected: Vec<_> = zones.iter().map(|&zone| (zone, player)).collect();
            let fixed = game.world.resource::<Seen<InFixed>>();
            assert_eq!(fixed.entered, expected, "{fps} fps: fixed reader, entered");
            assert_eq!(fixed.exited, expected, "{fps} fps: fixed reader, exited");
            let update = game.world.resource::<Seen<InUpdate>>();
            assert_eq!(
                update.entered, expected,
                "{fps} fps: update reader, entered"
            );
            assert_eq!(update.exited, expected, "{fps} fps: update reader, exited");
        }
    }

    #[test]
    fn fixed_rate_follows_settings() {
        let mut game = game_with_player();
        game.world.resource_mut::<Settings>().fixed_hz = 240.0;
        assert_eq!(game.frame(0.1).fixed_steps, 24);
    }
}
