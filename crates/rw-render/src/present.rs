//! Showing the camera raster in a window (`RwCameraShowRaster`): the scene is drawn into the
//! usual off-screen [`Target`] (so a window frame and a headless render are the same pixels)
//! and copied to the window's surface by one full-screen triangle.

use rw_core::native::RgbaImage;

use crate::error::{RenderError, Result};
use crate::renderer::{Renderer, Target};

/// A window surface and the pass that copies a [`Target`] onto it.
pub struct Presenter {
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
}

impl Presenter {
    /// Configures `surface` for `renderer`'s device at `width × height`, preferring a
    /// non-sRGB format (RenderWare's colours are display values, not linear ones).
    pub fn new(
        renderer: &Renderer,
        surface: wgpu::Surface<'static>,
        width: u32,
        height: u32,
    ) -> Result<Presenter> {
        let gpu = &renderer.gpu;
        let caps = surface.get_capabilities(&gpu.adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| !f.is_srgb())
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| RenderError::Device("the window surface has no formats".into()))?;
        // Reading the window's own pixels back (screenshots) needs COPY_SRC, where offered.
        let usage =
            wgpu::TextureUsages::RENDER_ATTACHMENT | (caps.usages & wgpu::TextureUsages::COPY_SRC);
        let config = wgpu::SurfaceConfiguration {
            usage,
            format,
            width: width.max(1),
            height: height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
        };
        let d = &gpu.device;
        let shader = d.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("rw present"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shaders/present.wgsl").into()),
        });
        let layout = crate::pipeline::texture_sampler_layout(d, "rw present");
        let pl = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("rw present"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = d.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("rw present"),
            layout: Some(&pl),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            multiview_mask: None,
            cache: None,
        });
        let sampler = d.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("rw present"),
            ..Default::default()
        });
        let p = Presenter {
            surface,
            config,
            pipeline,
            layout,
            sampler,
        };
        gpu.checked(|| {
            p.surface.configure(d, &p.config);
            Ok(())
        })?;
        Ok(p)
    }

    /// The surface size.
    pub fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    /// Reconfigures the surface after the window was resized (sides of 0 are ignored: a
    /// minimised window).
    pub fn resize(&mut self, renderer: &Renderer, width: u32, height: u32) -> Result<()> {
        if width == 0 || height == 0 {
            return Ok(());
        }
        self.config.width = width;
        self.config.height = height;
        renderer.gpu.checked(|| {
            self.surface.configure(&renderer.gpu.device, &self.config);
            Ok(())
        })
    }

    /// Whether [`show`](Self::show) can read the window's pixels back.
    pub fn can_capture(&self) -> bool {
        self.config.usage.contains(wgpu::TextureUsages::COPY_SRC)
            && matches!(
                self.config.format,
                wgpu::TextureFormat::Rgba8Unorm | wgpu::TextureFormat::Bgra8Unorm
            )
    }

    /// `RwCameraShowRaster`: copies `target` onto the window and presents it; with `capture`
    /// (and [`can_capture`](Self::can_capture)) also returns the window's pixels as shown,
    /// RGBA, row 0 at the top. A surface that is out of date or lost is reconfigured and the
    /// frame skipped (`Ok(None)`).
    pub fn show(
        &mut self,
        renderer: &Renderer,
        target: &Target,
        capture: bool,
    ) -> Result<Option<RgbaImage>> {
        let gpu = &renderer.gpu;
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&gpu.device, &self.config);
                return Ok(None);
            }
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
                return Ok(None);
            }
            other => return Err(RenderError::Device(format!("window surface: {other:?}"))),
        };
        gpu.checked(|| {
            let view = frame.texture.create_view(&Default::default());
            let bg = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("rw present"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(target.color_view()),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Sampler(&self.sampler),
                    },
                ],
            });
            let mut enc = gpu.device.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("rw present"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: None,
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &bg, &[]);
                pass.draw(0..3, 0..1);
            }
            gpu.queue.submit([enc.finish()]);
            Ok(())
        })?;
        let shot = if capture && self.can_capture() {
            let (w, h) = (frame.texture.width(), frame.texture.height());
            let mut pixels = renderer.read_back(&frame.texture, wgpu::TextureAspect::All, w, h)?;
            if self.config.format == wgpu::TextureFormat::Bgra8Unorm {
                for p in pixels.chunks_exact_mut(4) {
                    p.swap(0, 2);
                }
            }
            Some(RgbaImage {
                width: w,
                height: h,
                pixels,
            })
        } else {
            None
        };
        frame.present();
        Ok(shot)
    }
}
