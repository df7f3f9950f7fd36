//! Errors of rw-render (RenderWare reports these through `RwErrorGet`; here they are values).

/// What can go wrong while creating a device, preparing a scene or drawing a frame.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No wgpu adapter on the Vulkan backend (install Mesa's lavapipe: `mesa-vulkan-drivers`).
    #[error(
        "no GPU adapter found on the wgpu Vulkan backend ({0}); on Debian install \
         mesa-vulkan-drivers (lavapipe, adapter \"llvmpipe\")"
    )]
    NoAdapter(String),
    /// `Adapter::request_device` failed.
    #[error("requesting a wgpu device failed: {0}")]
    Device(String),
    /// wgpu reported a validation or out-of-memory error while drawing.
    #[error("wgpu error: {0}")]
    Gpu(String),
    /// The camera cannot produce an image (zero-area view window, bad clip planes, …).
    #[error("invalid camera: {0}")]
    Camera(String),
    /// A render target of zero or excessive size.
    #[error("invalid render target size {0}x{1} (each side must be 1..={2})")]
    TargetSize(u32, u32, u32),
    /// Scene input that cannot be drawn at all.
    #[error("{0}")]
    Scene(String),
    /// Reading the image back from the GPU failed.
    #[error("GPU read-back failed: {0}")]
    Readback(String),
}

/// `Result` with [`RenderError`].
pub type Result<T> = std::result::Result<T, RenderError>;
