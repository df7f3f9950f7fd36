//! Render pipelines (spec rendering §4.9): one `RenderPipeline` per combination of blend
//! factors, depth test/write, cull mode and shade mode, over one vertex layout and the default
//! WGSL shader; plus the `RwCameraClear` pipelines.

use std::collections::HashMap;

use bytemuck::{Pod, Zeroable};

use crate::material::DrawUniform;
use crate::state::{blend_factor, CullMode};

/// The colour target format (no sRGB anywhere, §7.2).
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// The depth format (§1.5).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// One vertex as uploaded: position, normal, prelight colour, first and second UV sets.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Vertex {
    /// Position (object or world space).
    pub pos: [f32; 3],
    /// Normal (zero without normals).
    pub normal: [f32; 3],
    /// Prelight RGBA (white without prelight).
    pub color: [u8; 4],
    /// UV set 0.
    pub uv: [f32; 2],
    /// UV set 1 (the MatFX dual pass's; a copy of set 0 without one).
    pub uv2: [f32; 2],
}

const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 5] = wgpu::vertex_attr_array![
    0 => Float32x3, 1 => Float32x3, 2 => Unorm8x4, 3 => Float32x2, 4 => Float32x2
];

/// The states a pipeline bakes in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PipelineKey {
    /// Blend factors (src, dst) when blending is on.
    pub blend: Option<(u8, u8)>,
    /// `rwRENDERSTATEZTESTENABLE`.
    pub z_test: bool,
    /// `rwRENDERSTATEZWRITEENABLE`.
    pub z_write: bool,
    /// `rwRENDERSTATECULLMODE`.
    pub cull: CullMode,
    /// `rwSHADEMODEFLAT`.
    pub flat: bool,
    /// MatFX effect passes: the blend leaves the framebuffer's alpha as it is (the factors
    /// apply to colour only).
    pub keep_alpha: bool,
}

/// A bind group layout of one filterable 2D texture (binding 0) and its sampler (binding 1),
/// for the fragment stage.
pub fn texture_sampler_layout(device: &wgpu::Device, label: &str) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    })
}

/// Bind group layouts, shader modules and the pipeline cache.
pub struct Pipelines {
    /// Group 0: the frame uniform.
    pub frame_layout: wgpu::BindGroupLayout,
    /// Group 1: the per-draw uniform (dynamic offset).
    pub draw_layout: wgpu::BindGroupLayout,
    /// Group 2: texture and sampler.
    pub texture_layout: wgpu::BindGroupLayout,
    /// Clear pipelines' group 0.
    pub clear_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    gouraud: wgpu::ShaderModule,
    flat: wgpu::ShaderModule,
    clear_module: wgpu::ShaderModule,
    clear_pipeline_layout: wgpu::PipelineLayout,
    cache: HashMap<PipelineKey, wgpu::RenderPipeline>,
    clear_cache: HashMap<(bool, bool), wgpu::RenderPipeline>,
}

const DEFAULT_WGSL: &str = include_str!("shaders/default.wgsl");
const CLEAR_WGSL: &str = include_str!("shaders/clear.wgsl");

fn uniform_entry(binding: u32, dynamic: bool, size: u64) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: dynamic,
            min_binding_size: wgpu::BufferSize::new(size),
        },
        count: None,
    }
}

impl Pipelines {
    /// Compiles the shaders and creates the layouts.
    pub fn new(device: &wgpu::Device) -> Pipelines {
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("rw frame"),
            entries: &[uniform_entry(
                0,
                false,
                std::mem::size_of::<crate::material::FrameUniform>() as u64,
            )],
        });
        let draw_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("rw draw"),
            entries: &[uniform_entry(
                0,
                true,
                std::mem::size_of::<DrawUniform>() as u64,
            )],
        });
        let texture_layout = texture_sampler_layout(device, "rw texture");
        let clear_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("rw clear"),
            entries: &[uniform_entry(0, false, 16)],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("rw default"),
            bind_group_layouts: &[
                Some(&frame_layout),
                Some(&draw_layout),
                Some(&texture_layout),
            ],
            immediate_size: 0,
        });
        let clear_pipeline_layout =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("rw clear"),
                bind_group_layouts: &[Some(&clear_layout)],
                immediate_size: 0,
            });
        let module = |label: &str, src: String| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(src.into()),
            })
        };
        Pipelines {
            gouraud: module("rw default gouraud", DEFAULT_WGSL.replace("/*SHADE*/", "")),
            flat: module(
                "rw default flat",
                DEFAULT_WGSL.replace("/*SHADE*/", "@interpolate(flat)"),
            ),
            clear_module: module("rw clear", CLEAR_WGSL.to_string()),
            frame_layout,
            draw_layout,
            texture_layout,
            clear_layout,
            layout,
            clear_pipeline_layout,
            cache: HashMap::new(),
            clear_cache: HashMap::new(),
        }
    }

    /// Creates the pipeline for `key` if it is not cached yet.
    pub fn ensure(&mut self, device: &wgpu::Device, key: PipelineKey) {
        if self.cache.contains_key(&key) {
            return;
        }
        let module = if key.flat { &self.flat } else { &self.gouraud };
        let blend = key.blend.map(|(s, d)| {
            let c = wgpu::BlendComponent {
                src_factor: blend_factor(s),
                dst_factor: blend_factor(d),
                operation: wgpu::BlendOperation::Add,
            };
            let alpha = if key.keep_alpha {
                wgpu::BlendComponent {
                    src_factor: wgpu::BlendFactor::Zero,
                    dst_factor: wgpu::BlendFactor::One,
                    operation: wgpu::BlendOperation::Add,
                }
            } else {
                c
            };
            wgpu::BlendState { color: c, alpha }
        });
        let p = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("rw default"),
            layout: Some(&self.layout),
            vertex: wgpu::VertexState {
                module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &VERTEX_ATTRIBUTES,
                }],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                strip_index_format: None,
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: match key.cull {
                    CullMode::None => None,
                    CullMode::Back => Some(wgpu::Face::Back),
                    CullMode::Front => Some(wgpu::Face::Front),
                },
                unclipped_depth: false,
                polygon_mode: wgpu::PolygonMode::Fill,
                conservative: false,
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(key.z_write),
                depth_compare: Some(if key.z_test {
                    wgpu::CompareFunction::LessEqual
                } else {
                    wgpu::CompareFunction::Always
                }),
                stencil: wgpu::StencilState::default(),
                bias: wgpu::DepthBiasState::default(),
            }),
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: COLOR_FORMAT,
                    blend: Some(blend.unwrap_or(wgpu::BlendState::REPLACE)),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        self.cache.insert(key, p);
    }

    /// A cached pipeline (after [`ensure`](Self::ensure)).
    pub fn get(&self, key: &PipelineKey) -> Option<&wgpu::RenderPipeline> {
        self.cache.get(key)
    }

    /// The `RwCameraClear` pipeline writing the image and/or Z.
    pub fn clear(&mut self, device: &wgpu::Device, image: bool, z: bool) -> &wgpu::RenderPipeline {
        let (module, layout) = (&self.clear_module, &self.clear_pipeline_layout);
        self.clear_cache.entry((image, z)).or_insert_with(|| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("rw clear"),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(z),
                    depth_compare: Some(wgpu::CompareFunction::Always),
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                }),
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOR_FORMAT,
                        blend: None,
                        write_mask: if image {
                            wgpu::ColorWrites::ALL
                        } else {
                            wgpu::ColorWrites::empty()
                        },
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        })
    }
}
