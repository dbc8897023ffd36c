//! `spotdog drive`: the simulation runs live in real time and a page on 127.0.0.1 shows
//! it and drives it. One thread steps the robot at the control rate, paced by the wall
//! clock; the HTTP server (tiny_http) answers the page:
//!
//! | request | answer |
//! |---|---|
//! | `GET /` | the page (and `GET /favicon.ico`: 204, no icon) |
//! | `GET /frames?after=N` | the frames since N (at most the last 10 s), the scene, the commands, the status, the speed and the real-time factor |
//! | `GET /terrain?x=X&y=Y` | the terrain's heights on 8 m × 8 m around (X, Y) m |
//! | `POST /command` | `{"speed_mps": V, "turn_deg_s": R}` (either or both, within the robot file's `[steer]` limits) |
//! | `POST /scene` | `{"terrain": "plane", "slope_deg": 5, "heading_deg": 0, "controller": "pid"}` (any of them): the robot starts again there |
//! | `POST /reset` | the robot starts again on the same scene |
//! | `POST /quit` | ends the drive (the page sends it when it is closed) |
//!
//! The commands are a forward speed and a yaw rate for the steering ([`crate::steer`]:
//! per-side strides, skid steering), which the controller walks with, as `spotdog eval
//! --speed V --turn-rate R` does. A request the server cannot take gets
//! 400 (a bad body or value, with the reason), 404 (an unknown path) or 405 (a wrong
//! method), never a panic.

use std::collections::VecDeque;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use serde::Deserialize;

use crate::config::Setup;
use crate::env::{Env, Scenario, StepInfo};
use crate::eval::{Controller, OpenLoop, PolicyController};
use crate::obs::OBS_DIM;
use crate::pid::{Pid, PidConfig};
use crate::policy::LinearPolicy;
use crate::sim::terrain::{Terrain, TerrainKind};
use crate::steer::{Command, Steering};

/// The frames kept for the page (10 s at 50 Hz).
const KEEP_FRAMES: usize = 500;
/// Behind the wall clock by more than this, the simulation stops catching up (s).
const MAX_LAG_S: f64 = 0.25;
/// After a fall, the robot starts again after this long (s).
const RESTART_AFTER_S: f64 = 2.0;
/// With no request for this long after the page was first seen, the page is taken as
/// closed and the drive ends (s).
const PAGE_GONE_S: f64 = 20.0;
/// The terrain a page gets around a point: half the side (m).
const TERRAIN_HALF_M: f64 = 4.0;
/// The steepest slope the page may ask for (degrees), as `spotdog eval --slope`.
const MAX_SLOPE_DEG: f64 = 45.0;

/// Which controller walks the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// The trained policy.
    Policy,
    /// The PID posture baseline.
    Pid,
    /// The nominal trot.
    OpenLoop,
}

impl ControllerKind {
    fn name(self) -> &'static str {
        match self {
            Self::Policy => "policy",
            Self::Pid => "pid",
            Self::OpenLoop => "open-loop",
        }
    }
}

/// Where the robot walks and who walks it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scene {
    /// Plane, ramp or hills.
    pub terrain: TerrainKind,
    /// Slope of the incline (rad).
    pub slope_rad: f64,
    /// Walking direction against the fall line (rad).
    pub heading_rad: f64,
    /// The controller.
    pub controller: ControllerKind,
    /// Sensor noise seed (and the hills field's).
    pub seed: u64,
}

/// What `spotdog drive` needs.
#[derive(Debug, Clone)]
pub struct DriveOptions {
    /// Where to listen.
    pub address: SocketAddr,
    /// The robot and the world.
    pub setup: Setup,
    /// The policy for `policy`.
    pub policy: LinearPolicy,
    /// The PID gains for `pid`.
    pub pid: PidConfig,
    /// The first scene.
    pub scene: Scene,
    /// Stop after this long (s; `None`: until Ctrl-C or the page is closed).
    pub seconds: Option<f64>,
}

/// How a drive went.
#[derive(Debug, Clone, Copy)]
pub struct DriveSummary {
    /// Simulated time (s).
    pub simulated_s: f64,
    /// Wall-clock time of the simulation thread (s).
    pub wall_s: f64,
    /// Of which the robot stood waiting to start again after a fall (s).
    pub paused_s: f64,
    /// Time spent computing steps (s): the share of one core the live simulation needs.
    pub busy_s: f64,
    /// Control steps that ran more than `MAX_LAG_S` (0.25 s) behind the clock.
    pub late_steps: u64,
    /// Why it ended.
    pub ended_by: Ending,
}

/// Why a drive ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// Ctrl-C.
    Interrupted,
    /// The page said it was closed, or stopped asking.
    PageClosed,
    /// `--seconds` ran out.
    TimeUp,
}

impl std::fmt::Display for Ending {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(match self {
            Self::Interrupted => "Ctrl-C",
            Self::PageClosed => "the page was closed",
            Self::TimeUp => "the time was up",
        })
    }
}

/// Something that stopped the drive from starting.
#[derive(Debug, thiserror::Error)]
pub enum DriveError {
    /// The address cannot be listened on.
    #[error("cannot listen on {address}: {message}")]
    Listen {
        /// The address.
        address: SocketAddr,
        /// Why.
        message: String,
    },
    /// The robot cannot be built.
    #[error("cannot build the robot: {0}")]
    Robot(#[from] crate::kinematics::KinematicsError),
}

/// The commands the page sets.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Commands {
    speed_mps: f64,
    turn_rad_s: f64,
}

impl Commands {
    fn command(&self) -> Command {
        Command::Velocity { speed_mps: self.speed_mps, yaw_rate_rad_s: self.turn_rad_s }
    }
}

/// What the simulation thread and the server share.
struct Live {
    /// The last frames, each with its number.
    frames: VecDeque<(u64, String)>,
    /// The number of the next frame.
    next: u64,
    scene: Scene,
    /// Counts scene changes and restarts: a page redraws the terrain when it changes.
    scene_id: u64,
    pending: Option<Scene>,
    commands: Commands,
    status: String,
    speed_mps: f64,
    yaw_rate_deg_s: f64,
    simulated_s: f64,
    wall_s: f64,
    paused_s: f64,
    busy_s: f64,
    late_steps: u64,
}

fn lock(live: &Mutex<Live>) -> MutexGuard<'_, Live> {
    // A panic elsewhere cannot leave Live half-changed in a way that matters here.
    live.lock().unwrap_or_else(|e| e.into_inner())
}

fn scenario(scene: &Scene) -> Scenario {
    Scenario { terrain: scene.terrain, slope_rad: scene.slope_rad, heading_rad: scene.heading_rad, seed: scene.seed }
}

fn controller(opts: &DriveOptions, kind: ControllerKind) -> Box<dyn Controller + Send> {
    match kind {
        ControllerKind::Policy => Box::new(PolicyController { policy: opts.policy.clone() }),
        ControllerKind::Pid => Box::new(Pid::new(opts.pid.clone())),
        ControllerKind::OpenLoop => Box::new(OpenLoop),
    }
}

/// One robot on one scene.
struct Walker {
    env: Env,
    controller: Box<dyn Controller + Send>,
    obs: [f64; OBS_DIM],
    terrain: Terrain,
    /// The wall time a fallen robot starts again at.
    restart_at: Option<Instant>,
}

impl Walker {
    fn new(opts: &DriveOptions, scene: &Scene, commands: Commands) -> Result<Self, DriveError> {
        let mut sim = opts.setup.sim.clone();
        sim.episode.steps = usize::MAX / 4;
        let mut env = Env::new(&opts.setup.robot, &sim, scenario(scene))?;
        let robot = &opts.setup.robot;
        env.calibrate_gyro(robot.steer.gyro_calibration_s);
        env.set_steering(Some(Steering::new(&robot.steer, &robot.gait, commands.command())));
        let obs = env.observation();
        let terrain =
            Terrain::new(scene.terrain, scene.slope_rad, scene.heading_rad, scene.seed, &opts.setup.sim.terrain);
        Ok(Self { env, controller: controller(opts, scene.controller), obs, terrain, restart_at: None })
    }
}

/// Whether the trunk is still on ground the world has (the hills field is finite).
fn on_the_field(opts: &DriveOptions, scene: &Scene, s: &StepInfo) -> bool {
    let p = s.body.position_m;
    let half = match scene.terrain {
        TerrainKind::Hills => 0.5 * opts.setup.sim.terrain.hills.size_m - 1.0,
        TerrainKind::Plane | TerrainKind::Ramp => 150.0,
    };
    p.x.abs() < half && p.y.abs() < half
}

/// Runs the drive until Ctrl-C (`interrupted`), the page closes, or `opts.seconds`;
/// `on_listening` gets the address actually bound (port 0 picks a free one).
pub fn drive(
    opts: &DriveOptions,
    interrupted: &AtomicBool,
    on_listening: &mut dyn FnMut(SocketAddr),
) -> Result<DriveSummary, DriveError> {
    let server = tiny_http::Server::http(opts.address)
        .map_err(|e| DriveError::Listen { address: opts.address, message: e.to_string() })?;
    let bound = server.server_addr().to_ip().unwrap_or(opts.address);
    let commands = Commands { speed_mps: own_speed_mps(&opts.setup), turn_rad_s: 0.0 };
    let walker = Walker::new(opts, &opts.scene, commands)?;
    let live = Arc::new(Mutex::new(Live {
        frames: VecDeque::with_capacity(KEEP_FRAMES),
        next: 0,
        scene: opts.scene,
        scene_id: 0,
        pending: None,
        commands,
        status: "walking".into(),
        speed_mps: 0.0,
        yaw_rate_deg_s: 0.0,
        simulated_s: 0.0,
        wall_s: 0.0,
        paused_s: 0.0,
        busy_s: 0.0,
        late_steps: 0,
    }));
    let terrain = Arc::new(Mutex::new(walker.terrain));
    let stop = AtomicBool::new(false);
    on_listening(bound);
    let started = Instant::now();
    let ended_by = std::thread::scope(|scope| {
        let sim_thread = scope.spawn(|| simulate(opts, walker, &live, &terrain, &stop));
        let mut last_request: Option<Instant> = None;
        let ended = loop {
            if interrupted.load(Ordering::SeqCst) {
                break Ending::Interrupted;
            }
            if opts.seconds.is_some_and(|s| started.elapsed().as_secs_f64() >= s) {
                break Ending::TimeUp;
            }
            if last_request.is_some_and(|t| t.elapsed().as_secs_f64() > PAGE_GONE_S) {
                break Ending::PageClosed;
            }
            if sim_thread.is_finished() {
                break Ending::PageClosed;
            }
            let Ok(Some(request)) = server.recv_timeout(Duration::from_millis(100)) else { continue };
            last_request = Some(Instant::now());
            if answer(opts, request, &live, &terrain) == Answered::Quit {
                break Ending::PageClosed;
            }
        };
        stop.store(true, Ordering::SeqCst);
        // The simulation thread returns its error, if it had one (a robot that cannot be
        // built on a scene the page asked for is refused before it gets there).
        let _ = sim_thread.join();
        ended
    });
    let l = lock(&live);
    Ok(DriveSummary {
        simulated_s: l.simulated_s,
        wall_s: l.wall_s,
        paused_s: l.paused_s,
        busy_s: l.busy_s,
        late_steps: l.late_steps,
        ended_by,
    })
}

/// The simulation thread: steps the robot at the control rate, paced by the wall clock.
fn simulate(opts: &DriveOptions, mut walker: Walker, live: &Mutex<Live>, terrain: &Mutex<Terrain>, stop: &AtomicBool) {
    let dt_s = 1.0 / opts.setup.sim.physics.control_hz;
    let started = Instant::now();
    let mut deadline = started;
    let mut scene = opts.scene;
    let mut speed = 0.0;
    let mut yaw_rate = 0.0;
    let mut frame = String::with_capacity(1024);
    while !stop.load(Ordering::SeqCst) {
        let (pending, commands) = {
            let mut l = lock(live);
            (l.pending.take(), l.commands)
        };
        let restart = walker.restart_at.is_some_and(|t| Instant::now() >= t);
        if pending.is_some() || restart {
            scene = pending.unwrap_or(scene);
            match Walker::new(opts, &scene, commands) {
                Ok(w) => walker = w,
                Err(e) => {
                    lock(live).status = format!("cannot build the robot there: {e}");
                    walker.restart_at = None;
                    continue;
                }
            }
            *terrain.lock().unwrap_or_else(|e| e.into_inner()) = walker.terrain;
            let mut l = lock(live);
            l.scene = scene;
            l.scene_id += 1;
            l.frames.clear();
            l.status = "walking".into();
            deadline = Instant::now();
        }
        if walker.restart_at.is_some() {
            lock(live).paused_s += dt_s;
        } else {
            let busy = Instant::now();
            walker.env.set_command(commands.command());
            let step = walker.env.step(&walker.controller.act(&walker.obs));
            walker.obs = step.obs;
            let s = step.info;
            let yaw = s.body.euler().yaw_rad;
            let forward = s.body.linvel_mps.x * yaw.cos() + s.body.linvel_mps.y * yaw.sin();
            // Smoothed over about half a second: a trot's speed swings within a step.
            let k = dt_s / 0.5;
            speed += k * (forward - speed);
            yaw_rate += k * (s.body.angvel_rad_s.z.to_degrees() - yaw_rate);
            frame.clear();
            super::frame_json(&opts.setup.robot, &s, &mut frame);
            let busy_s = busy.elapsed().as_secs_f64();
            let mut l = lock(live);
            let n = l.next;
            l.frames.push_back((n, frame.clone()));
            while l.frames.len() > KEEP_FRAMES {
                l.frames.pop_front();
            }
            l.next += 1;
            l.speed_mps = speed;
            l.yaw_rate_deg_s = yaw_rate;
            l.simulated_s += dt_s;
            l.busy_s += busy_s;
            if let Some(t) = step.termination {
                l.status = format!("{} — starting again", termination_text(t));
                walker.restart_at = Some(Instant::now() + Duration::from_secs_f64(RESTART_AFTER_S));
            } else if !on_the_field(opts, &scene, &s) {
                l.status = "at the edge of the terrain — starting again".into();
                walker.restart_at = Some(Instant::now() + Duration::from_secs_f64(RESTART_AFTER_S));
            }
        }
        deadline += Duration::from_secs_f64(dt_s);
        let now = Instant::now();
        if now > deadline + Duration::from_secs_f64(MAX_LAG_S) {
            lock(live).late_steps += 1;
            deadline = now;
        } else if deadline > now {
            std::thread::sleep(deadline - now);
        }
        lock(live).wall_s = started.elapsed().as_secs_f64();
    }
}

fn termination_text(t: crate::env::Termination) -> String {
    use crate::env::Termination as T;
    match t {
        T::Fell { roll_dev_rad, pitch_dev_rad } => format!(
            "fell (roll {:.0}°, pitch {:.0}° from the slope)",
            roll_dev_rad.to_degrees(),
            pitch_dev_rad.to_degrees()
        ),
        T::BodyContact => "the trunk touched the ground".into(),
        T::NonFiniteState => "the physics failed (non-finite state)".into(),
        T::NonFiniteAction => "the controller gave a non-finite action".into(),
    }
}

#[derive(Debug, PartialEq, Eq)]
enum Answered {
    Done,
    Quit,
}

/// The body of a `POST /command`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CommandBody {
    speed_mps: Option<f64>,
    turn_deg_s: Option<f64>,
}

/// The body of a `POST /scene`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneBody {
    terrain: Option<TerrainKind>,
    slope_deg: Option<f64>,
    heading_deg: Option<f64>,
    controller: Option<ControllerKind>,
}

fn within(name: &str, v: Option<f64>, lo: f64, hi: f64) -> Result<Option<f64>, String> {
    match v {
        Some(x) if !(x.is_finite() && (lo..=hi).contains(&x)) => {
            Err(format!("{name} = {x} is out of range: it must be a number from {lo} to {hi}"))
        }
        _ => Ok(v),
    }
}

fn json_response(status: u16, body: String) -> tiny_http::Response<std::io::Cursor<Vec<u8>>> {
    let header = tiny_http::Header::from_bytes(&b"Content-Type"[..], &b"application/json"[..]);
    let mut r = tiny_http::Response::from_string(body).with_status_code(status);
    if let Ok(h) = header {
        r = r.with_header(h);
    }
    if let Ok(h) = tiny_http::Header::from_bytes(&b"Cache-Control"[..], &b"no-store"[..]) {
        r = r.with_header(h);
    }
    r
}

fn error(status: u16, message: &str) -> tiny_http::Response<std::io::Cursor<Vec<u8>>> {
    json_response(status, serde_json::json!({ "error": message }).to_string())
}

/// The query parameter `key` of `url` as a number.
fn query_number(url: &str, key: &str) -> Result<Option<f64>, String> {
    let Some((_, query)) = url.split_once('?') else { return Ok(None) };
    for pair in query.split('&') {
        if let Some((k, v)) = pair.split_once('=')
            && k == key
        {
            return v
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .map(Some)
                .ok_or_else(|| format!("{key}={v}: not a number"));
        }
    }
    Ok(None)
}

/// Answers one request; a broken connection is the page's business, not the server's.
fn answer(
    opts: &DriveOptions,
    mut request: tiny_http::Request,
    live: &Mutex<Live>,
    terrain: &Mutex<Terrain>,
) -> Answered {
    use tiny_http::Method;
    let url = request.url().to_string();
    let path = url.split('?').next().unwrap_or("").to_string();
    let method = request.method().clone();
    let mut body = String::new();
    if method == Method::Post {
        use std::io::Read;
        if request.as_reader().take(64 * 1024).read_to_string(&mut body).is_err() {
            let _ = request.respond(error(400, "the body is not UTF-8 text"));
            return Answered::Done;
        }
    }
    let allowed = match path.as_str() {
        "/" | "/frames" | "/terrain" | "/favicon.ico" => Method::Get,
        "/command" | "/scene" | "/reset" | "/quit" => Method::Post,
        _ => {
            let _ = request.respond(error(404, &format!("no such page: {path}")));
            return Answered::Done;
        }
    };
    if method != allowed {
        let _ = request.respond(error(405, &format!("{path} takes {allowed}, not {method}")));
        return Answered::Done;
    }
    let response = match path.as_str() {
        "/" => {
            let page = page(opts);
            let mut r = tiny_http::Response::from_string(page);
            if let Ok(h) = tiny_http::Header::from_bytes(&b"Content-Type"[..], &b"text/html; charset=utf-8"[..]) {
                r = r.with_header(h);
            }
            let _ = request.respond(r);
            return Answered::Done;
        }
        // The browser asks for an icon; there is none, and that is no error.
        "/favicon.ico" => {
            let _ = request.respond(tiny_http::Response::empty(204));
            return Answered::Done;
        }
        "/frames" => match query_number(&url, "after") {
            Ok(after) => json_response(200, frames_json(&lock(live), after.map(|a| a.max(0.0) as u64))),
            Err(e) => error(400, &e),
        },
        "/terrain" => match (query_number(&url, "x"), query_number(&url, "y")) {
            (Ok(x), Ok(y)) => {
                let (x, y) = (x.unwrap_or(0.0), y.unwrap_or(0.0));
                let t = *terrain.lock().unwrap_or_else(|e| e.into_inner());
                json_response(
                    200,
                    super::terrain_json(
                        &t,
                        (x - TERRAIN_HALF_M, x + TERRAIN_HALF_M),
                        (y - TERRAIN_HALF_M, y + TERRAIN_HALF_M),
                    ),
                )
            }
            (Err(e), _) | (_, Err(e)) => error(400, &e),
        },
        "/command" => match serde_json::from_str::<CommandBody>(&body).map_err(|e| e.to_string()).and_then(|c| {
            let st = &opts.setup.robot.steer;
            let w = st.max_yaw_rate_deg_s;
            Ok((
                within("speed_mps", c.speed_mps, st.min_speed_mps, st.max_speed_mps)?,
                within("turn_deg_s", c.turn_deg_s, -w, w)?,
            ))
        }) {
            Ok((speed, turn)) => {
                let mut l = lock(live);
                l.commands.speed_mps = speed.unwrap_or(l.commands.speed_mps);
                l.commands.turn_rad_s = turn.map_or(l.commands.turn_rad_s, f64::to_radians);
                json_response(200, commands_json(&l.commands))
            }
            Err(e) => error(400, &format!("bad command: {e}")),
        },
        "/scene" => match serde_json::from_str::<SceneBody>(&body).map_err(|e| e.to_string()).and_then(|s| {
            let slope = within("slope_deg", s.slope_deg, -MAX_SLOPE_DEG, MAX_SLOPE_DEG)?;
            let heading = within("heading_deg", s.heading_deg, -360.0, 360.0)?;
            Ok((s, slope, heading))
        }) {
            Ok((s, slope, heading)) => {
                let mut l = lock(live);
                let mut scene = l.pending.unwrap_or(l.scene);
                scene.terrain = s.terrain.unwrap_or(scene.terrain);
                scene.slope_rad = slope.map_or(scene.slope_rad, f64::to_radians);
                scene.heading_rad = heading.map_or(scene.heading_rad, f64::to_radians);
                scene.controller = s.controller.unwrap_or(scene.controller);
                l.pending = Some(scene);
                json_response(200, scene_json(&scene))
            }
            Err(e) => error(400, &format!("bad scene: {e}")),
        },
        "/reset" => {
            let mut l = lock(live);
            l.pending = Some(l.pending.unwrap_or(l.scene));
            json_response(200, "{\"reset\":true}".into())
        }
        _ => {
            let _ = request.respond(json_response(200, "{\"quit\":true}".into()));
            return Answered::Quit;
        }
    };
    let _ = request.respond(response);
    Answered::Done
}

fn commands_json(c: &Commands) -> String {
    serde_json::json!({ "speed_mps": c.speed_mps, "turn_deg_s": c.turn_rad_s.to_degrees() }).to_string()
}

/// The gait's own speed (m/s): a stance foot moves a step length in duty / f seconds.
fn own_speed_mps(setup: &Setup) -> f64 {
    let g = &setup.robot.gait;
    g.step_length_m.nominal * g.frequency_hz / g.duty_factor
}

fn scene_json(s: &Scene) -> String {
    let terrain = match s.terrain {
        TerrainKind::Plane => "plane",
        TerrainKind::Ramp => "ramp",
        TerrainKind::Hills => "hills",
    };
    serde_json::json!({
        "terrain": terrain,
        "slope_deg": s.slope_rad.to_degrees(),
        "heading_deg": s.heading_rad.to_degrees(),
        "controller": s.controller.name(),
        "seed": s.seed,
    })
    .to_string()
}

fn frames_json(l: &Live, after: Option<u64>) -> String {
    let from = after.map_or(0, |a| a + 1);
    let mut out = format!(
        "{{\"scene\":{},\"scene_id\":{},\"status\":{},\"commands\":{},\"speed_mps\":{:.4},\"yaw_rate_deg_s\":{:.3},\"simulated_s\":{:.3},\"wall_s\":{:.3},\"paused_s\":{:.3},\"busy_s\":{:.4},\"late_steps\":{},\"next\":{},\"frames\":[",
        scene_json(&l.scene),
        l.scene_id,
        serde_json::Value::String(l.status.clone()),
        commands_json(&l.commands),
        l.speed_mps,
        l.yaw_rate_deg_s,
        l.simulated_s,
        l.wall_s,
        l.paused_s,
        l.busy_s,
        l.late_steps,
        l.next
    );
    let mut first = true;
    for (n, f) in l.frames.iter().filter(|(n, _)| *n >= from) {
        if !first {
            out.push(',');
        }
        first = false;
        out.push_str(&format!("[{n},"));
        out.push_str(&f[1..]);
    }
    out.push_str("]}");
    out
}

fn page(opts: &DriveOptions) -> String {
    let st = &opts.setup.robot.steer;
    let data = format!(
        "{{\"robot\":{},\"limits\":{}}}",
        super::robot_json(&opts.setup.robot),
        serde_json::json!({
            "min_speed_mps": st.min_speed_mps,
            "max_speed_mps": st.max_speed_mps,
            "max_turn_deg_s": st.max_yaw_rate_deg_s,
            "own_speed_mps": own_speed_mps(&opts.setup),
        })
    );
    super::page(super::DRIVE_HTML, "spotdog drive", &data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_values_are_named() {
        let e = within("speed_mps", Some(2.0), -0.1, 0.35).unwrap_err();
        assert!(e.contains("speed_mps = 2") && e.contains("from -0.1 to 0.35"), "{e}");
        assert!(within("turn", Some(f64::NAN), -1.0, 1.0).is_err());
        assert_eq!(within("turn", None, -1.0, 1.0), Ok(None));
        assert_eq!(query_number("/frames?after=12", "after"), Ok(Some(12.0)));
        assert!(query_number("/frames?after=x", "after").is_err());
    }
}
