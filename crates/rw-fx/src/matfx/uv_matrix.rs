//! The 2D part of an `RwMatrix` that RpMatFX's UV transform uses (seed ch. 22, L2601–2609):
//! `u' = right.x·u + up.x·v + pos.x`, `v' = right.y·u + up.y·v + pos.y` — row vectors, as
//! every RenderWare matrix.

use rw_core::types::{RwMatrix, V3d};

/// The UV-transform matrix of `RpMatFXMaterialSetUVTransformMatrices`: the `right`, `up` and
/// `pos` rows of an `RwMatrix` restricted to x and y (the `at` row and every z are ignored).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvMatrix {
    /// `right.x, right.y`.
    pub right: [f32; 2],
    /// `up.x, up.y`.
    pub up: [f32; 2],
    /// `pos.x, pos.y`.
    pub pos: [f32; 2],
}

impl Default for UvMatrix {
    fn default() -> Self {
        UvMatrix::IDENTITY
    }
}

impl UvMatrix {
    /// `RwMatrixSetIdentity`'s 2D part.
    pub const IDENTITY: UvMatrix = UvMatrix {
        right: [1.0, 0.0],
        up: [0.0, 1.0],
        pos: [0.0, 0.0],
    };

    /// `RwMatrixTranslate` by `(x, y)` on the identity.
    pub fn translation(x: f32, y: f32) -> UvMatrix {
        UvMatrix {
            pos: [x, y],
            ..UvMatrix::IDENTITY
        }
    }

    /// `RwMatrixScale` by `(sx, sy)` on the identity.
    pub fn scale(sx: f32, sy: f32) -> UvMatrix {
        UvMatrix {
            right: [sx, 0.0],
            up: [0.0, sy],
            pos: [0.0, 0.0],
        }
    }

    /// `RwMatrixRotate` about z by `radians`: `right = (cos, sin)`, `up = (−sin, cos)`.
    pub fn rotation(radians: f32) -> UvMatrix {
        let (s, c) = radians.sin_cos();
        UvMatrix {
            right: [c, s],
            up: [-s, c],
            pos: [0.0, 0.0],
        }
    }

    /// The six numbers in RpUVAnim's linear keyframe order: `right.x, right.y, up.x, up.y,
    /// pos.x, pos.y`.
    pub fn to_array(&self) -> [f32; 6] {
        [
            self.right[0],
            self.right[1],
            self.up[0],
            self.up[1],
            self.pos[0],
            self.pos[1],
        ]
    }

    /// The matrix from six numbers in [`UvMatrix::to_array`] order.
    pub fn from_array(a: [f32; 6]) -> UvMatrix {
        UvMatrix {
            right: [a[0], a[1]],
            up: [a[2], a[3]],
            pos: [a[4], a[5]],
        }
    }

    /// Transforms a texture coordinate: `(u, v)·M`.
    pub fn transform(&self, u: f32, v: f32) -> (f32, f32) {
        (
            self.right[0] * u + self.up[0] * v + self.pos[0],
            self.right[1] * u + self.up[1] * v + self.pos[1],
        )
    }

    /// `RwMatrixMultiply(out, self, b)`: `self·b` with row vectors, so `self` acts first.
    #[inline]
    pub fn mul(&self, b: &UvMatrix) -> UvMatrix {
        let row = |x: f32, y: f32| [x * b.right[0] + y * b.up[0], x * b.right[1] + y * b.up[1]];
        let p = row(self.pos[0], self.pos[1]);
        UvMatrix {
            right: row(self.right[0], self.right[1]),
            up: row(self.up[0], self.up[1]),
            pos: [p[0] + b.pos[0], p[1] + b.pos[1]],
        }
    }

    /// The 2D part of an `RwMatrix`.
    pub fn from_rw(m: &RwMatrix) -> UvMatrix {
        UvMatrix {
            right: [m.right.x, m.right.y],
            up: [m.up.x, m.up.y],
            pos: [m.pos.x, m.pos.y],
        }
    }

    /// An `RwMatrix` with this 2D part, `at = (0, 0, 1)` and z components 0.
    pub fn to_rw(&self) -> RwMatrix {
        RwMatrix {
            right: V3d::new(self.right[0], self.right[1], 0.0),
            up: V3d::new(self.up[0], self.up[1], 0.0),
            at: V3d::new(0.0, 0.0, 1.0),
            pos: V3d::new(self.pos[0], self.pos[1], 0.0),
            flags: 0,
        }
    }

    /// Whether every component is within `tol` of `o`'s.
    pub fn approx_eq(&self, o: &UvMatrix, tol: f32) -> bool {
        self.to_array()
            .iter()
            .zip(o.to_array())
            .all(|(a, b)| (a - b).abs() <= tol)
    }
}
