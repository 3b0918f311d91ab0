//! The texture buffers the 3D shading passes sample (`texture.glsl`),
//! resident on the device while the scene's textures are unchanged. Only a
//! variant that samples textures binds them, so an untextured scene with
//! its specialised variant holds and uploads nothing here.

use ash::vk;

use super::strategy::Context;
use crate::gpu::buffer::Buffer;
use crate::gpu::resident::Resident;
use crate::gpu::{Gpu, GpuResult};
use crate::scene::space::Scene3D;
use crate::shade::texture;

pub struct TextureBuffers {
    info: Resident,
    texels: Resident,
}

impl Default for TextureBuffers {
    fn default() -> TextureBuffers {
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        TextureBuffers {
            info: Resident::new("texture table", usage),
            texels: Resident::new("texels", usage),
        }
    }
}

impl TextureBuffers {
    /// Holds `scene`'s texture table and texels on the device.
    pub fn hold(&mut self, cx: &mut Context, scene: &Scene3D) -> GpuResult<()> {
        let packed = texture::pack(scene);
        cx.hold(&mut self.info, bytemuck::cast_slice(&packed.info))?;
        cx.hold(&mut self.texels, bytemuck::cast_slice(&packed.texels))
    }

    /// The table and the texels, in binding order (after `hold`).
    pub fn buffers(&self) -> [&Buffer; 2] {
        [self.info.buffer(), self.texels.buffer()]
    }

    pub fn destroy(self, gpu: &Gpu) {
        self.info.destroy(gpu);
        self.texels.destroy(gpu);
    }
}
