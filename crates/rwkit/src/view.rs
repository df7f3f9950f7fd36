//! `rwkit view FILE|--sample`: the scene `rwkit render` draws, in a window (winit + wgpu on
//! Vulkan), with its animations playing in real time and an orbit camera: drag with the left
//! button to orbit, the wheel to zoom, Space to pause, Escape to quit. Each frame is the
//! SDK viewer's loop: `RpHAnimHierarchyAddAnimTime` / `RpMorphAtomicAddTime` /
//! `RpDMorphAtomicAddTime`, `RwCameraClear`, `RpClumpRender` / `RpWorldRender`,
//! `RwCameraShowRaster`. `--frames N` quits after N frames and prints the frame rate;
//! `--screenshot OUT.png` saves the last frame's camera raster.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use clap::Args;
use glam::Vec3;
use rw_core::native::RgbaImage;
use rw_core::types::{Rgba, Sphere};
use rw_render::light::SceneLight;
use rw_render::present::Presenter;
use rw_render::skin::AnimatedClump;
use rw_render::{Gpu, RenderCamera, Renderer, Scene, Target, CLEAR_IMAGE, CLEAR_Z};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use crate::render::{check_scene_args, file_scene, parse_size, SceneArgs};

/// Arguments of `rwkit view`.
#[derive(Args, Debug)]
pub struct ViewArgs {
    /// What to draw.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Initial window size `WxH`.
    #[arg(long, default_value = "1280x720")]
    pub size: String,
    /// Quit after this many frames and print the frame rate.
    #[arg(long)]
    pub frames: Option<u64>,
    /// Save the last frame's image to this PNG when the window closes.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
}

/// What plays: a file's scene with its animations, or the built-in sample.
enum Playing {
    File(Box<rw_render::load::AnimatedScene>),
    Sample {
        clump: Box<AnimatedClump>,
        scene: Box<Scene>,
        time: f32,
    },
}

impl Playing {
    fn scene(&self) -> &Scene {
        match self {
            Playing::File(a) => &a.scene,
            Playing::Sample { scene, .. } => scene,
        }
    }

    fn scene_mut(&mut self) -> &mut Scene {
        match self {
            Playing::File(a) => &mut a.scene,
            Playing::Sample { scene, .. } => scene,
        }
    }

    fn advance(&mut self, dt: f32) -> Result<(), String> {
        match self {
            Playing::File(a) => a.advance(dt).map_err(|e| e.to_string()),
            Playing::Sample { clump, scene, time } => {
                *time += dt;
                rw_render::sample::pose_sample(clump, *time).map_err(|e| e.to_string())?;
                clump.refresh_scene(scene, 0).map_err(|e| e.to_string())
            }
        }
    }
}

/// The orbit camera: yaw and pitch about the scene's bounding sphere, and a zoom factor.
#[derive(Debug, Clone, Copy)]
pub struct Orbit {
    /// The sphere looked at.
    pub sphere: Sphere,
    /// Radians about +Y (0: the eye on +Z).
    pub yaw: f32,
    /// Radians above the horizon, within ±85°.
    pub pitch: f32,
    /// Distance as a multiple of the framing distance, 0.2..=10.
    pub zoom: f32,
}

impl Orbit {
    /// The orbit that `rwkit render --camera auto` starts from (eye towards (0.5, 0.4, 1)).
    pub fn new(sphere: Sphere) -> Orbit {
        let d = Vec3::new(0.5, 0.4, 1.0).normalize();
        Orbit {
            sphere,
            yaw: d.x.atan2(d.z),
            pitch: d.y.asin(),
            zoom: 1.0,
        }
    }

    /// Drags by `dx, dy` pixels.
    pub fn drag(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * 0.01;
        self.pitch = (self.pitch + dy * 0.01).clamp(-85f32.to_radians(), 85f32.to_radians());
    }

    /// Zooms by `steps` wheel steps (positive: closer).
    pub fn wheel(&mut self, steps: f32) {
        self.zoom = (self.zoom * 0.9f32.powf(steps)).clamp(0.2, 10.0);
    }

    /// The camera for a `width × height` raster: 60° horizontal field of view, the sphere
    /// framed at zoom 1, near and far planes around the sphere.
    pub fn camera(&self, width: u32, height: u32) -> Result<RenderCamera, String> {
        let dir = Vec3::new(
            self.pitch.cos() * self.yaw.sin(),
            self.pitch.sin(),
            self.pitch.cos() * self.yaw.cos(),
        );
        let base = RenderCamera::framing(&self.sphere, dir, Vec3::Y, width, height)
            .map_err(|e| e.to_string())?;
        let r = if self.sphere.radius.is_finite() && self.sphere.radius > 0.0 {
            self.sphere.radius
        } else {
            1.0
        };
        let dist = (base.ltm.pos - self.sphere.center).length() * self.zoom;
        let mut cam = base;
        cam.look_at(self.sphere.center + dir * dist, self.sphere.center, Vec3::Y)
            .map_err(|e| e.to_string())?;
        cam.near = (dist - r * 1.5).max(dist * 0.01);
        cam.far = dist + r * 1.5;
        cam.fog_plane = cam.near;
        Ok(cam)
    }
}

struct Viewer {
    window: Arc<Window>,
    renderer: Renderer,
    presenter: Presenter,
    target: Target,
    playing: Playing,
    orbit: Orbit,
    lights: Vec<SceneLight>,
}

impl Viewer {
    /// One frame; with `capture`, the window's pixels as shown (when the surface allows).
    fn frame(&mut self, dt: f32, capture: bool) -> Result<Option<RgbaImage>, String> {
        self.playing.advance(dt)?;
        let (w, h) = (self.target.width, self.target.height);
        let cam = self.orbit.camera(w, h)?;
        let lights = if self.lights.is_empty() {
            rw_render::light::viewer_lights(&cam)
        } else {
            self.lights.clone()
        };
        let scene = self.playing.scene_mut();
        scene.camera = cam;
        scene.lights = lights;
        let r = &mut self.renderer;
        let e = |e: rw_render::RenderError| e.to_string();
        r.clear(
            &self.target,
            Rgba::new(48, 48, 56, 255),
            CLEAR_IMAGE | CLEAR_Z,
            None,
        )
        .map_err(e)?;
        r.draw(self.playing.scene(), &self.target).map_err(e)?;
        self.presenter.show(r, &self.target, capture).map_err(e)
    }

    fn resize(&mut self, size: PhysicalSize<u32>) -> Result<(), String> {
        if size.width == 0 || size.height == 0 {
            return Ok(());
        }
        let e = |e: rw_render::RenderError| e.to_string();
        self.target = self
            .renderer
            .create_target(size.width, size.height)
            .map_err(e)?;
        self.presenter
            .resize(&self.renderer, size.width, size.height)
            .map_err(e)
    }
}

struct App {
    args: ViewArgs,
    viewer: Option<Viewer>,
    error: Option<String>,
    frames: u64,
    started: Option<Instant>,
    last: Option<Instant>,
    paused: bool,
    dragging: bool,
    cursor: Option<(f64, f64)>,
    /// The window's pixels of the last frame, when captured.
    shot: Option<RgbaImage>,
}

impl App {
    fn start(&mut self, el: &ActiveEventLoop) -> Result<Viewer, String> {
        let (w, h) = parse_size(&self.args.size)?;
        let sa = &self.args.scene;
        let lights = check_scene_args(sa)?;
        let playing = match (&sa.file, sa.sample) {
            (_, true) => {
                let (clump, scene) =
                    rw_render::sample::sample_animated(sa.time, w, h).map_err(|e| e.to_string())?;
                Playing::Sample {
                    clump: Box::new(clump),
                    scene: Box::new(scene),
                    time: sa.time,
                }
            }
            (Some(f), false) => Playing::File(Box::new(file_scene(sa, f)?)),
            (None, false) => return Err("give a FILE or --sample".into()),
        };
        let title = match &sa.file {
            Some(f) => format!("rwkit view — {}", f.display()),
            None => "rwkit view — sample".into(),
        };
        let window = Arc::new(
            el.create_window(
                Window::default_attributes()
                    .with_title(title)
                    .with_inner_size(PhysicalSize::new(w, h)),
            )
            .map_err(|e| format!("opening a window: {e}"))?,
        );
        let (gpu, surface) = Gpu::for_window(Box::new(el.owned_display_handle()), window.clone())
            .map_err(|e| e.to_string())?;
        let renderer = Renderer::new(gpu);
        let size = window.inner_size();
        let (w, h) = (size.width.max(1), size.height.max(1));
        let presenter = Presenter::new(&renderer, surface, w, h).map_err(|e| e.to_string())?;
        let target = renderer.create_target(w, h).map_err(|e| e.to_string())?;
        let orbit = Orbit::new(playing.scene().bounding_sphere());
        for warning in &playing.scene().warnings {
            eprintln!("rwkit: warning: {warning}");
        }
        Ok(Viewer {
            window,
            renderer,
            presenter,
            target,
            playing,
            orbit,
            lights,
        })
    }

    fn fail(&mut self, el: &ActiveEventLoop, e: String) {
        self.error.get_or_insert(e);
        el.exit();
    }

    fn redraw(&mut self, el: &ActiveEventLoop) {
        let now = Instant::now();
        let dt = match (self.last, self.paused) {
            (Some(l), false) => (now - l).as_secs_f32().min(0.1),
            _ => 0.0,
        };
        self.last = Some(now);
        self.started.get_or_insert(now);
        let Some(v) = self.viewer.as_mut() else {
            return;
        };
        let last = self.args.frames.is_some_and(|n| self.frames + 1 >= n);
        match v.frame(dt, last && self.args.screenshot.is_some()) {
            Ok(shot) => self.shot = shot.or(self.shot.take()),
            Err(e) => return self.fail(el, e),
        }
        self.frames += 1;
        if last {
            el.exit();
        } else {
            v.window.request_redraw();
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.viewer.is_some() {
            return;
        }
        match self.start(el) {
            Ok(v) => {
                v.window.request_redraw();
                self.viewer = Some(v);
            }
            Err(e) => self.fail(el, e),
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => el.exit(),
            WindowEvent::Resized(size) => {
                if let Some(Err(e)) = self.viewer.as_mut().map(|v| v.resize(size)) {
                    self.fail(el, e);
                }
            }
            WindowEvent::RedrawRequested => self.redraw(el),
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => self.dragging = state == ElementState::Pressed,
            WindowEvent::CursorMoved { position, .. } => {
                let p = (position.x, position.y);
                if let (true, Some(c), Some(v)) = (self.dragging, self.cursor, &mut self.viewer) {
                    v.orbit.drag((p.0 - c.0) as f32, (p.1 - c.1) as f32);
                }
                self.cursor = Some(p);
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                if let Some(v) = &mut self.viewer {
                    v.orbit.wheel(steps);
                }
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                match event.logical_key {
                    Key::Named(NamedKey::Escape) => el.exit(),
                    Key::Named(NamedKey::Space) => self.paused = !self.paused,
                    _ => {}
                }
            }
            _ => {}
        }
    }
}

/// Runs `rwkit view`.
pub fn run(args: ViewArgs) -> Result<(), String> {
    let el = EventLoop::new().map_err(|e| format!("no window system (is DISPLAY set?): {e}"))?;
    el.set_control_flow(ControlFlow::Poll);
    let mut app = App {
        args,
        viewer: None,
        error: None,
        frames: 0,
        started: None,
        last: None,
        paused: false,
        dragging: false,
        cursor: None,
        shot: None,
    };
    el.run_app(&mut app)
        .map_err(|e| format!("window event loop: {e}"))?;
    if let Some(e) = app.error {
        return Err(e);
    }
    let Some(v) = &app.viewer else {
        return Err("the window never opened".into());
    };
    if let Some(t0) = app.started {
        let secs = t0.elapsed().as_secs_f64();
        println!(
            "{} frames in {secs:.2} s: {:.1} fps at {}x{} on {}",
            app.frames,
            app.frames as f64 / secs.max(1e-9),
            v.target.width,
            v.target.height,
            v.renderer.adapter_name()
        );
    }
    if let Some(path) = &app.args.screenshot {
        // The window's own pixels when the surface can be read back, else the camera raster
        // that was shown.
        let img = match app.shot.take() {
            Some(img) => img,
            None => v
                .renderer
                .read_color(&v.target)
                .map_err(|e| e.to_string())?,
        };
        crate::render::write_png(path, &img)?;
        println!(
            "{}: {}x{} ({})",
            path.display(),
            img.width,
            img.height,
            if v.presenter.can_capture() {
                "the window's pixels"
            } else {
                "the camera raster"
            }
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere() -> Sphere {
        Sphere {
            center: Vec3::new(1.0, 2.0, 3.0),
            radius: 2.0,
        }
    }

    #[test]
    fn the_first_orbit_is_render_auto() {
        let o = Orbit::new(sphere());
        let a = o.camera(160, 120).unwrap();
        let b =
            RenderCamera::framing(&sphere(), Vec3::new(0.5, 0.4, 1.0), Vec3::Y, 160, 120).unwrap();
        assert!(
            (a.ltm.pos - b.ltm.pos).length() < 1e-4,
            "{:?} {:?}",
            a.ltm.pos,
            b.ltm.pos
        );
        assert!((a.ltm.at - b.ltm.at).length() < 1e-5);
        assert!((a.near - b.near).abs() < 1e-4 && (a.far - b.far).abs() < 1e-4);
    }

    #[test]
    fn orbit_keeps_its_distance_and_limits() {
        let mut o = Orbit::new(sphere());
        let d0 = (o.camera(100, 100).unwrap().ltm.pos - sphere().center).length();
        o.drag(300.0, 0.0);
        let c = o.camera(100, 100).unwrap();
        assert!(((c.ltm.pos - sphere().center).length() - d0).abs() < 1e-3);
        // Looking at the centre.
        let to = (sphere().center - c.ltm.pos).normalize();
        assert!((to - c.ltm.at).length() < 1e-4);
        o.drag(0.0, 1e6);
        assert!((o.pitch - 85f32.to_radians()).abs() < 1e-6);
        o.drag(0.0, -1e6);
        assert!((o.pitch + 85f32.to_radians()).abs() < 1e-6);
        o.wheel(1.0);
        assert!((o.zoom - 0.9).abs() < 1e-6);
        let c = o.camera(100, 100).unwrap();
        assert!(((c.ltm.pos - sphere().center).length() - 0.9 * d0).abs() < 1e-3);
        o.wheel(1000.0);
        assert_eq!(o.zoom, 0.2);
        o.wheel(-1000.0);
        assert_eq!(o.zoom, 10.0);
        assert!(c.near > 0.0 && c.far > c.near);
    }
}
