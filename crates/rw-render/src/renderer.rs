//! The renderer (`RpWorldRender`, `RpClumpRender`, `RwCameraClear` on the PC driver): CPU
//! frame preparation ([`prepare`]: vertex, index and uniform data in draw order) and its
//! execution on a wgpu device into an `Rgba8Unorm` + `Depth32Float` target that is read back.

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Mat3, Mat4};
use rw_core::geometry::flags;
use rw_core::native::RgbaImage;
use rw_core::types::Rgba;

use crate::camera::rw_to_mat4;
use crate::device::Gpu;
use crate::error::{RenderError, Result};
use crate::light::{lights_for_atomic, lights_for_sector, LightList};
use crate::material::{
    draw_flags, rgba_f32, DrawMaterial, DrawUniform, FrameUniform, LightUniform,
    DRAW_UNIFORM_STRIDE, MAX_LIGHTS,
};
use crate::pipeline::{PipelineKey, Pipelines, Vertex, COLOR_FORMAT, DEPTH_FORMAT};
use crate::scene::{DrawGeometry, DrawUnit, Scene, Source};
use crate::state::{AlphaTest, ColourOrder, OrderMode, ShadeMode};
use crate::texture::{RenderTexture, SamplerKey};

/// `rwCAMERACLEARIMAGE`.
pub const CLEAR_IMAGE: u32 = 1;
/// `rwCAMERACLEARZ`.
pub const CLEAR_Z: u32 = 2;

/// One prepared draw call.
#[derive(Debug, Clone)]
pub struct PreparedDraw {
    /// What it draws.
    pub unit: DrawUnit,
    /// Its uniform block.
    pub uniform: DrawUniform,
    /// The pipeline states.
    pub key: PipelineKey,
    /// First index in the frame's index array.
    pub first_index: u32,
    /// Number of indices.
    pub index_count: u32,
    /// Added to every index.
    pub base_vertex: i32,
    /// The texture (None: a white 1×1 stand-in, not applied).
    pub texture: Option<Arc<RenderTexture>>,
    /// Its sampler.
    pub sampler: SamplerKey,
    /// The lights the draw uses (for tests of §2.5).
    pub lights: LightList,
}

/// A frame ready for the GPU: every vertex and index, the frame uniform and the draws in order.
#[derive(Debug, Clone, Default)]
pub struct PreparedFrame {
    /// Vertices of every drawn object.
    pub vertices: Vec<Vertex>,
    /// Triangle-list indices of every draw.
    pub indices: Vec<u32>,
    /// Draws in order.
    pub draws: Vec<PreparedDraw>,
    /// The frame uniform.
    pub frame: Option<FrameUniform>,
    /// Warnings (camera orthonormalised, …).
    pub warnings: Vec<String>,
}

fn cols(m: Mat4) -> [[f32; 4]; 4] {
    m.to_cols_array_2d()
}

fn light_uniforms(list: &LightList) -> [LightUniform; MAX_LIGHTS] {
    let mut out = [LightUniform {
        pos_type: [0.0; 4],
        dir_radius: [0.0; 4],
        color_cos: [0.0; 4],
    }; MAX_LIGHTS];
    for (o, l) in out.iter_mut().zip(&list.lights) {
        let p = l.position();
        let d = l.direction();
        o.pos_type = [p.x, p.y, p.z, f32::from(l.light_type)];
        o.dir_radius = [d.x, d.y, d.z, l.radius];
        o.color_cos = [l.color.x, l.color.y, l.color.z, -l.minus_cos_angle];
    }
    out
}

pub(crate) fn push_vertices(out: &mut Vec<Vertex>, g: &DrawGeometry) {
    out.reserve(g.positions.len());
    for (i, p) in g.positions.iter().enumerate() {
        let n = g.normals.as_ref().map_or(glam::Vec3::ZERO, |n| n[i]);
        let c = g.prelit.as_ref().map_or(Rgba::WHITE, |c| c[i]);
        let uv = g.uvs.as_ref().map_or(glam::Vec2::ZERO, |u| u[i]);
        let uv2 = g.uvs2.as_ref().map_or(uv, |u| u[i]);
        out.push(Vertex {
            pos: p.to_array(),
            normal: n.to_array(),
            color: [c.r, c.g, c.b, c.a],
            uv: uv.to_array(),
            uv2: uv2.to_array(),
        });
    }
}

/// CPU frame preparation: the draw list of [`Scene::draw_list`] turned into vertex, index and
/// uniform data — per draw the LTM, normal matrix and clip matrix, the lights that reach it
/// (§2.5), whether lighting is on (§2.6), the colour-equation flags (§3.3), texture (§3.4),
/// blend and alpha test (§3.5, §4.5), Z and cull states. Errors for an invalid camera.
pub fn prepare(scene: &Scene) -> Result<PreparedFrame> {
    scene.camera.validate()?;
    let mut frame = PreparedFrame::default();
    let (_, changed) = scene.camera.orthonormal_ltm();
    if changed {
        frame
            .warnings
            .push("the camera LTM is not orthonormal; orthonormalised".into());
    }
    let clip = scene.camera.clip_matrix();
    let st = &scene.state;
    frame.frame = Some(FrameUniform {
        view: cols(scene.camera.view_matrix()),
        fog: [
            if st.fog {
                st.fog_type as u32 as f32
            } else {
                0.0
            },
            scene.camera.fog_plane,
            scene.camera.far,
            st.fog_density,
        ],
        fog_color: rgba_f32(st.fog_color),
        model: [scene.lighting as u32, 0, 0, 0],
    });
    let cap = scene.max_lights.min(MAX_LIGHTS);
    let mut base: HashMap<Source, (i32, LightList, Mat4)> = HashMap::new();
    let default_material = DrawMaterial::default();
    for unit in scene.draw_list() {
        let Some((g, mats)) = scene.source(unit.source) else {
            continue;
        };
        let Some(mesh) = g.meshes.get(unit.mesh) else {
            continue;
        };
        if let std::collections::hash_map::Entry::Vacant(slot) = base.entry(unit.source) {
            let b = frame.vertices.len() as i32;
            push_vertices(&mut frame.vertices, g);
            let has_normals = g.normals.is_some();
            let (lights, world) = match unit.source {
                Source::Atomic(i) => {
                    let a = &scene.atomics[i];
                    let l = if scene.world_current {
                        lights_for_atomic(
                            &scene.lights,
                            &a.world_bounding_sphere(),
                            a.in_world,
                            has_normals,
                            cap,
                        )
                    } else {
                        LightList::default()
                    };
                    (l, rw_to_mat4(&a.ltm))
                }
                Source::Sector(k) => {
                    let l = match (&scene.world, scene.world_current) {
                        (Some(w), true) => lights_for_sector(
                            &scene.lights,
                            |l| {
                                let r = glam::Vec3::splat(l.radius);
                                let p = l.position();
                                w.bsp.sectors_overlapping(p - r, p + r).contains(&k)
                            },
                            cap,
                        ),
                        _ => LightList::default(),
                    };
                    (l, Mat4::IDENTITY)
                }
            };
            slot.insert((b, lights, world));
        }
        let (b, lights, world) = &base[&unit.source];
        let mat = mats.get(mesh.material).unwrap_or(&default_material);
        let textured = g.can_texture() && mat.texture.is_some();
        let lit = g.flags & flags::LIGHT != 0 && lights.any;
        let mut f = 0;
        if lit {
            f |= draw_flags::LIT;
        }
        if g.prelit.is_some() {
            f |= draw_flags::PRELIT;
        }
        if g.flags & flags::MODULATE_MATERIAL_COLOR != 0 {
            f |= draw_flags::MODULATE;
        }
        if textured {
            f |= draw_flags::TEXTURED;
        }
        if g.normals.is_some() {
            f |= draw_flags::NORMALS;
        }
        if scene.colour_order == ColourOrder::Ps2 {
            f |= draw_flags::PS2_ORDER;
        }
        let alpha_func = if unit.blended && st.alpha_test != AlphaTest::Always {
            st.alpha_test as u32
        } else {
            0
        };
        let n3 = Mat3::from_mat4(*world);
        let normal = if n3.determinant().abs() > 1e-20 {
            Mat4::from_mat3(n3.inverse().transpose())
        } else {
            Mat4::from_mat3(n3)
        };
        let (bu, bv) = mat.sampler.border_axes();
        let uniform = DrawUniform {
            clip: cols(clip * *world),
            world: cols(*world),
            normal: cols(normal),
            material: rgba_f32(mat.color),
            surface: [mat.surface.ambient, mat.surface.diffuse, 0.0, 0.0],
            ambient: lights.ambient.extend(0.0).to_array(),
            flags: [
                f,
                alpha_func,
                u32::from(st.alpha_ref),
                if lit { lights.lights.len() as u32 } else { 0 },
            ],
            uv0: [
                mat.uv_matrix[0][0],
                mat.uv_matrix[0][1],
                mat.uv_matrix[0][2],
                0.0,
            ],
            uv1: [
                mat.uv_matrix[1][0],
                mat.uv_matrix[1][1],
                mat.uv_matrix[1][2],
                0.0,
            ],
            border: rgba_f32(st.border_color),
            border_axes: [u32::from(bu), u32::from(bv), 0, 0],
            lights: light_uniforms(lights),
            fx: [0; 4],
            env_x: [0.0; 4],
            env_y: [0.0; 4],
            fx_pad: [0.0; 4],
        };
        let z_write = st.z_write
            && !(unit.blended && scene.order == OrderMode::Sorted && !scene.blended_zwrite);
        let key = PipelineKey {
            blend: unit.blended.then_some((st.src_blend, st.dest_blend)),
            z_test: st.z_test,
            z_write,
            cull: st.cull,
            flat: st.shade == ShadeMode::Flat,
            keep_alpha: false,
        };
        let first_index = frame.indices.len() as u32;
        frame.indices.extend_from_slice(&mesh.indices);
        let draw = PreparedDraw {
            unit,
            uniform,
            key,
            first_index,
            index_count: mesh.indices.len() as u32,
            base_vertex: *b,
            texture: if textured { mat.texture.clone() } else { None },
            sampler: mat.sampler,
            lights: lights.clone(),
        };
        match mat
            .fx
            .as_deref()
            .filter(|_| scene.matfx_enabled(unit.source))
        {
            None => frame.draws.push(draw),
            Some(fx) => crate::matfx::push_passes(&mut frame, scene, g, mesh, fx, draw, *world),
        }
    }
    Ok(frame)
}

/// A camera raster and its Z raster on the GPU (`rwRASTERTYPECAMERA` + `rwRASTERTYPEZBUFFER`).
pub struct Target {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    depth: wgpu::Texture,
    depth_view: wgpu::TextureView,
}

impl Target {
    /// The camera raster's view (what [`crate::present::Presenter`] shows).
    pub fn color_view(&self) -> &wgpu::TextureView {
        &self.color_view
    }
}

struct GpuTexture {
    _keep: Arc<RenderTexture>,
    view: wgpu::TextureView,
}

/// Draws [`Scene`]s on a [`Gpu`].
pub struct Renderer {
    /// The device.
    pub gpu: Gpu,
    pipelines: Pipelines,
    frame_buf: wgpu::Buffer,
    frame_bg: wgpu::BindGroup,
    clear_buf: wgpu::Buffer,
    clear_bg: wgpu::BindGroup,
    draw_buf: Option<(wgpu::Buffer, wgpu::BindGroup, u64)>,
    vbuf: Option<(wgpu::Buffer, u64)>,
    ibuf: Option<(wgpu::Buffer, u64)>,
    textures: HashMap<usize, GpuTexture>,
    samplers: HashMap<SamplerKey, wgpu::Sampler>,
    bind_groups: HashMap<(usize, SamplerKey), wgpu::BindGroup>,
    white: Arc<RenderTexture>,
}

fn align(n: u64, a: u64) -> u64 {
    n.div_ceil(a) * a
}

impl Renderer {
    /// A renderer on a headless device ([`Gpu::headless`]).
    pub fn headless() -> Result<Renderer> {
        Ok(Renderer::new(Gpu::headless()?))
    }

    /// A renderer on a device.
    pub fn new(gpu: Gpu) -> Renderer {
        let d = &gpu.device;
        let pipelines = Pipelines::new(d);
        let frame_buf = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("rw frame uniform"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let frame_bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("rw frame"),
            layout: &pipelines.frame_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: frame_buf.as_entire_binding(),
            }],
        });
        let clear_buf = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("rw clear uniform"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let clear_bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("rw clear"),
            layout: &pipelines.clear_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: clear_buf.as_entire_binding(),
            }],
        });
        let white = Arc::new(RenderTexture {
            name: "white".into(),
            levels: vec![RgbaImage {
                width: 1,
                height: 1,
                pixels: vec![255; 4],
            }],
            has_alpha: false,
        });
        Renderer {
            gpu,
            pipelines,
            frame_buf,
            frame_bg,
            clear_buf,
            clear_bg,
            draw_buf: None,
            vbuf: None,
            ibuf: None,
            textures: HashMap::new(),
            samplers: HashMap::new(),
            bind_groups: HashMap::new(),
            white,
        }
    }

    /// The adapter's name.
    pub fn adapter_name(&self) -> &str {
        &self.gpu.adapter_name
    }

    /// `RwCameraCreate` + `RwRasterCreate` for the camera and Z rasters: a `width × height`
    /// target (each side 1..=the device's 2D limit).
    pub fn create_target(&self, width: u32, height: u32) -> Result<Target> {
        let max = self.gpu.device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::TargetSize(width, height, max));
        }
        let d = &self.gpu.device;
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let mk = |format, label| {
            d.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::COPY_SRC
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
        };
        let color = mk(COLOR_FORMAT, "rw camera raster");
        let depth = mk(DEPTH_FORMAT, "rw z raster");
        Ok(Target {
            width,
            height,
            color_view: color.create_view(&Default::default()),
            depth_view: depth.create_view(&Default::default()),
            color,
            depth,
        })
    }

    /// `RwCameraClear(camera, colour, mode)` (§1.10): IMAGE sets every pixel of `rect` (x, y,
    /// w, h; the whole target when `None`) to the colour, alpha included; Z sets depth to 1.
    pub fn clear(
        &mut self,
        target: &Target,
        color: Rgba,
        mode: u32,
        rect: Option<(u32, u32, u32, u32)>,
    ) -> Result<()> {
        let image = mode & CLEAR_IMAGE != 0;
        let z = mode & CLEAR_Z != 0;
        if !image && !z {
            return Ok(());
        }
        let (x, y, w, h) = rect.unwrap_or((0, 0, target.width, target.height));
        let x1 = x.saturating_add(w).min(target.width);
        let y1 = y.saturating_add(h).min(target.height);
        if x >= x1 || y >= y1 {
            return Ok(());
        }
        let gpu = &self.gpu;
        let pipelines = &mut self.pipelines;
        let clear_buf = &self.clear_buf;
        let clear_bg = &self.clear_bg;
        gpu.checked(|| {
            gpu.queue
                .write_buffer(clear_buf, 0, bytemuck::cast_slice(&rgba_f32(color)));
            let pipeline = pipelines.clear(&gpu.device, image, z);
            let mut enc = gpu.device.create_command_encoder(&Default::default());
            {
                let mut pass = begin_pass(&mut enc, target);
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, clear_bg, &[]);
                pass.set_scissor_rect(x, y, x1 - x, y1 - y);
                pass.draw(0..3, 0..1);
            }
            gpu.queue.submit([enc.finish()]);
            Ok(())
        })
    }

    fn texture_view(&mut self, t: &Arc<RenderTexture>) -> usize {
        let key = Arc::as_ptr(t) as usize;
        if self.textures.contains_key(&key) {
            return key;
        }
        let d = &self.gpu.device;
        let l0 = &t.levels[0];
        let tex = d.create_texture(&wgpu::TextureDescriptor {
            label: Some(&t.name),
            size: wgpu::Extent3d {
                width: l0.width,
                height: l0.height,
                depth_or_array_layers: 1,
            },
            mip_level_count: t.levels.len() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for (i, l) in t.levels.iter().enumerate() {
            self.gpu.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &tex,
                    mip_level: i as u32,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                &l.pixels,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(4 * l.width),
                    rows_per_image: Some(l.height),
                },
                wgpu::Extent3d {
                    width: l.width,
                    height: l.height,
                    depth_or_array_layers: 1,
                },
            );
        }
        let view = tex.create_view(&Default::default());
        self.textures.insert(
            key,
            GpuTexture {
                _keep: Arc::clone(t),
                view,
            },
        );
        key
    }

    fn texture_bind_group(&mut self, t: &Arc<RenderTexture>, s: SamplerKey) -> (usize, SamplerKey) {
        let key = self.texture_view(t);
        if self.bind_groups.contains_key(&(key, s)) {
            return (key, s);
        }
        let d = &self.gpu.device;
        let sampler = self
            .samplers
            .entry(s)
            .or_insert_with(|| d.create_sampler(&s.descriptor()));
        let bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("rw texture"),
            layout: &self.pipelines.texture_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&self.textures[&key].view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(sampler),
                },
            ],
        });
        self.bind_groups.insert((key, s), bg);
        (key, s)
    }

    fn ensure_buffer(
        device: &wgpu::Device,
        slot: &mut Option<(wgpu::Buffer, u64)>,
        size: u64,
        usage: wgpu::BufferUsages,
        label: &str,
    ) {
        if slot.as_ref().is_some_and(|(_, s)| *s >= size) {
            return;
        }
        let size = size.max(256).next_power_of_two();
        *slot = Some((
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            size,
        ));
    }

    /// Draws a prepared frame into `target` (no clear), inside error scopes: a wgpu validation
    /// error becomes [`RenderError::Gpu`].
    pub fn draw_prepared(&mut self, frame: &PreparedFrame, target: &Target) -> Result<()> {
        let Some(fu) = frame.frame else {
            return Ok(());
        };
        if frame.draws.is_empty() {
            return Ok(());
        }
        // Textures, bind groups and pipelines first (they must outlive the pass).
        let white = Arc::clone(&self.white);
        let mut groups = Vec::with_capacity(frame.draws.len());
        for d in &frame.draws {
            let t = d.texture.as_ref().unwrap_or(&white);
            groups.push(self.texture_bind_group(t, d.sampler));
            self.pipelines.ensure(&self.gpu.device, d.key);
        }
        let device = self.gpu.device.clone();
        let vsize = std::mem::size_of_val(&frame.vertices[..]) as u64;
        let isize = std::mem::size_of_val(&frame.indices[..]) as u64;
        Self::ensure_buffer(
            &device,
            &mut self.vbuf,
            align(vsize, 4),
            wgpu::BufferUsages::VERTEX,
            "rw vertices",
        );
        Self::ensure_buffer(
            &device,
            &mut self.ibuf,
            align(isize, 4),
            wgpu::BufferUsages::INDEX,
            "rw indices",
        );
        let dsize = DRAW_UNIFORM_STRIDE * frame.draws.len() as u64;
        if self.draw_buf.as_ref().is_none_or(|(_, _, s)| *s < dsize) {
            let size = dsize.max(DRAW_UNIFORM_STRIDE * 16).next_power_of_two();
            let buf = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("rw draw uniforms"),
                size,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("rw draw"),
                layout: &self.pipelines.draw_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &buf,
                        offset: 0,
                        size: wgpu::BufferSize::new(std::mem::size_of::<DrawUniform>() as u64),
                    }),
                }],
            });
            self.draw_buf = Some((buf, bg, size));
        }
        let mut ubytes = vec![0u8; dsize as usize];
        for (i, d) in frame.draws.iter().enumerate() {
            let o = i * DRAW_UNIFORM_STRIDE as usize;
            let b = bytemuck::bytes_of(&d.uniform);
            ubytes[o..o + b.len()].copy_from_slice(b);
        }
        let gpu = &self.gpu;
        let (vbuf, _) = self.vbuf.as_ref().expect("allocated above");
        let (ibuf, _) = self.ibuf.as_ref().expect("allocated above");
        let (dbuf, dbg, _) = self.draw_buf.as_ref().expect("allocated above");
        let pipelines = &self.pipelines;
        let bind_groups = &self.bind_groups;
        let frame_bg = &self.frame_bg;
        let frame_buf = &self.frame_buf;
        gpu.checked(|| {
            let q = &gpu.queue;
            q.write_buffer(frame_buf, 0, bytemuck::bytes_of(&fu));
            let mut vb = bytemuck::cast_slice::<Vertex, u8>(&frame.vertices).to_vec();
            vb.resize(align(vsize, 4) as usize, 0);
            if !vb.is_empty() {
                q.write_buffer(vbuf, 0, &vb);
            }
            if !frame.indices.is_empty() {
                q.write_buffer(ibuf, 0, bytemuck::cast_slice(&frame.indices));
            }
            q.write_buffer(dbuf, 0, &ubytes);
            let mut enc = gpu.device.create_command_encoder(&Default::default());
            {
                let mut pass = begin_pass(&mut enc, target);
                pass.set_bind_group(0, frame_bg, &[]);
                pass.set_vertex_buffer(0, vbuf.slice(..));
                pass.set_index_buffer(ibuf.slice(..), wgpu::IndexFormat::Uint32);
                for (i, d) in frame.draws.iter().enumerate() {
                    if d.index_count == 0 {
                        continue;
                    }
                    let (Some(p), Some(tbg)) = (pipelines.get(&d.key), bind_groups.get(&groups[i]))
                    else {
                        continue;
                    };
                    pass.set_pipeline(p);
                    pass.set_bind_group(1, dbg, &[(i as u64 * DRAW_UNIFORM_STRIDE) as u32]);
                    pass.set_bind_group(2, tbg, &[]);
                    pass.draw_indexed(
                        d.first_index..d.first_index + d.index_count,
                        d.base_vertex,
                        0..1,
                    );
                }
            }
            q.submit([enc.finish()]);
            Ok(())
        })
    }

    /// Prepares and draws a scene into `target` (no clear); returns the prepared frame (its
    /// draw order and light lists) with the scene's and the frame's warnings.
    pub fn draw(&mut self, scene: &Scene, target: &Target) -> Result<PreparedFrame> {
        let mut frame = prepare(scene)?;
        self.draw_prepared(&frame, target)?;
        let mut w = scene.warnings.clone();
        w.append(&mut frame.warnings);
        frame.warnings = w;
        Ok(frame)
    }

    /// One whole frame: a `width × height` target cleared to `clear` (image and Z), the scene
    /// drawn, the image read back.
    pub fn render(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        clear: Rgba,
    ) -> Result<(RgbaImage, PreparedFrame)> {
        scene.camera.validate()?;
        let t = self.create_target(width, height)?;
        self.clear(&t, clear, CLEAR_IMAGE | CLEAR_Z, None)?;
        let f = self.draw(scene, &t)?;
        Ok((self.read_color(&t)?, f))
    }

    pub(crate) fn read_back(
        &self,
        texture: &wgpu::Texture,
        aspect: wgpu::TextureAspect,
        w: u32,
        h: u32,
    ) -> Result<Vec<u8>> {
        let row = 4 * w;
        let padded = align(
            u64::from(row),
            u64::from(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT),
        ) as u32;
        let gpu = &self.gpu;
        let buf = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("rw readback"),
            size: u64::from(padded) * u64::from(h),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        gpu.checked(|| {
            let mut enc = gpu.device.create_command_encoder(&Default::default());
            enc.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer: &buf,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(padded),
                        rows_per_image: Some(h),
                    },
                },
                wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
            );
            gpu.queue.submit([enc.finish()]);
            Ok(())
        })?;
        let (tx, rx) = std::sync::mpsc::channel();
        buf.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        gpu.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| RenderError::Readback(e.to_string()))?
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let data = buf.slice(..).get_mapped_range();
        let mut out = Vec::with_capacity((row * h) as usize);
        for y in 0..h as usize {
            let s = y * padded as usize;
            out.extend_from_slice(&data[s..s + row as usize]);
        }
        drop(data);
        buf.unmap();
        Ok(out)
    }

    /// The camera raster's pixels (`RwRasterLock` on the camera raster), row 0 at the top.
    pub fn read_color(&self, target: &Target) -> Result<RgbaImage> {
        let pixels = self.read_back(
            &target.color,
            wgpu::TextureAspect::All,
            target.width,
            target.height,
        )?;
        Ok(RgbaImage {
            width: target.width,
            height: target.height,
            pixels,
        })
    }

    /// The Z raster's values (0 near … 1 far), row 0 at the top.
    pub fn read_depth(&self, target: &Target) -> Result<Vec<f32>> {
        let bytes = self.read_back(
            &target.depth,
            wgpu::TextureAspect::DepthOnly,
            target.width,
            target.height,
        )?;
        Ok(bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect())
    }
}

fn begin_pass<'a>(enc: &'a mut wgpu::CommandEncoder, target: &'a Target) -> wgpu::RenderPass<'a> {
    enc.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("rw camera update"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: &target.color_view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Load,
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: &target.depth_view,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Load,
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}
