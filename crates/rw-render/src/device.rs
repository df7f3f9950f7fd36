//! Device creation (the PC driver's `RwEngineOpen`/`RwEngineStart` device step): a wgpu
//! instance on the Vulkan backend, headless or for a window, its first adapter (Mesa's
//! lavapipe "llvmpipe" on the test machines) and a device whose uncaptured errors are
//! collected instead of panicking.

use std::sync::{Arc, Mutex};

use crate::error::{RenderError, Result};

/// A wgpu device and queue with the adapter's name (`RwEngineGetSubSystemInfo`).
pub struct Gpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter's name, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
    pub adapter_name: String,
    /// The adapter's features (BC compression, clamp-to-border, …).
    pub adapter_features: wgpu::Features,
    errors: Arc<Mutex<Vec<String>>>,
    /// The adapter (a window's surface asks it for its capabilities).
    pub adapter: wgpu::Adapter,
}

impl Gpu {
    /// `RwEngineStart` for an off-screen device: the first Vulkan adapter, no surface. Errors
    /// with [`RenderError::NoAdapter`] when there is none.
    pub fn headless() -> Result<Gpu> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::VULKAN;
        Gpu::on_instance(&wgpu::Instance::new(desc), None)
    }

    /// `RwEngineStart` for a window (`RwEngineOpen` with the window as the display): the
    /// display's Vulkan instance, a surface on `window` and an adapter that can present to it.
    pub fn for_window(
        display: Box<dyn wgpu::wgt::WgpuHasDisplayHandle>,
        window: impl Into<wgpu::SurfaceTarget<'static>>,
    ) -> Result<(Gpu, wgpu::Surface<'static>)> {
        let mut desc = wgpu::InstanceDescriptor::new_with_display_handle(display);
        desc.backends = wgpu::Backends::VULKAN;
        let instance = wgpu::Instance::new(desc);
        let surface = instance
            .create_surface(window)
            .map_err(|e| RenderError::Device(format!("window surface: {e}")))?;
        let gpu = Gpu::on_instance(&instance, Some(&surface))?;
        Ok((gpu, surface))
    }

    fn on_instance(
        instance: &wgpu::Instance,
        compatible_surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<Gpu> {
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::default(),
            force_fallback_adapter: false,
            compatible_surface,
        }))
        .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let adapter_features = adapter.features();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("rw-render"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::default().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&errors);
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut v) = sink.lock() {
                v.push(e.to_string());
            }
        }));
        Ok(Gpu {
            device,
            queue,
            adapter_name: info.name,
            adapter_features,
            errors,
            adapter,
        })
    }

    /// Errors wgpu reported outside an error scope since the last call.
    pub fn take_uncaptured_errors(&self) -> Vec<String> {
        self.errors
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default()
    }

    /// Runs `f` inside validation and out-of-memory error scopes and turns whatever they (or
    /// the uncaptured-error handler) caught into [`RenderError::Gpu`].
    pub fn checked<T>(&self, f: impl FnOnce() -> Result<T>) -> Result<T> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let r = f();
        let v = pollster::block_on(validation.pop());
        let o = pollster::block_on(oom.pop());
        let mut msgs: Vec<String> = v.into_iter().chain(o).map(|e| e.to_string()).collect();
        msgs.extend(self.take_uncaptured_errors());
        if !msgs.is_empty() {
            return Err(RenderError::Gpu(msgs.join("; ")));
        }
        r
    }
}
