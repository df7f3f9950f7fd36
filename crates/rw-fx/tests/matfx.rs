//! Acceptance tests of RpMatFX's data and streams (spec ch22-23 §1.1, §2.1, §4.1 and §7
//! tests 1, 4, 5, 6 — the parts that need no renderer), on synthetic materials with golden
//! bytes written out by hand, on the corpus, and on hostile input.

mod common;

use common::{read_material, write_material};

use rw_core::atomic::Atomic;
use rw_core::material::Material;
use rw_core::plugin::ExtData;
use rw_core::stream::{LibraryId, ReadCtx, Reader, Writer};
use rw_core::texture::Texture;
use rw_core::{Engine, Object, RwFile};
use rw_fx::matfx::{
    self, blend, Effects, MatFxMaterial, MatFxMaterialCodec, MatFxObject, Pass, PassKind, UvMatrix,
    MATFX_PLUGIN_ID,
};

fn engine() -> Engine {
    let mut e = Engine::init();
    matfx::attach(&mut e).unwrap();
    e.open().unwrap();
    e.start().unwrap();
    e
}

/// The payload of the material's 0x120 chunk as written.
fn matfx_body(m: &Material, e: &Engine) -> Option<Vec<u8>> {
    let bytes = write_material(m, e);
    let (back, _) = read_material(&bytes, e);
    let _ = back;
    // Walk: material → children → extension → entries.
    let c = Reader::new(&bytes, 0).chunk().unwrap();
    let ext = c.children().find(|k| k.type_id == 3)?;
    let fx = ext.children().find(|k| k.type_id == MATFX_PLUGIN_ID)?;
    Some(fx.payload.to_vec())
}

fn le(words: &[u32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

/// MatFX AT-1 (§1.1.1): for each effect, SetEffects gives GetEffects and the slot kinds of
/// the table; DUAL and DUALUVTRANSFORM default to (SRCALPHA 5, INVSRCALPHA 6); a material
/// without data reports NULL.
#[test]
fn matfx_at_1_slot_mapping() {
    use PassKind as K;
    let table = [
        (Effects::Null, [K::Null, K::Null]),
        (Effects::BumpMap, [K::BumpMap, K::Null]),
        (Effects::EnvMap, [K::EnvMap, K::Null]),
        (Effects::BumpEnvMap, [K::BumpMap, K::EnvMap]),
        (Effects::Dual, [K::Dual, K::Null]),
        (Effects::UvTransform, [K::UvTransform, K::Null]),
        (Effects::DualUvTransform, [K::UvTransform, K::Dual]),
    ];
    for (raw, (fx, kinds)) in table.iter().enumerate() {
        assert_eq!(Effects::from_raw(raw as u32), Some(*fx));
        assert_eq!(fx.raw(), raw as u32);
        let mut m = Material::new(LibraryId::DEFAULT);
        assert_eq!(matfx::material_get_effects(&m), Effects::Null);
        matfx::material_set_effects(&mut m, *fx);
        assert_eq!(matfx::material_get_effects(&m), *fx);
        let d = matfx::material_data(&m).unwrap();
        assert_eq!([d.passes[0].kind(), d.passes[1].kind()], *kinds);
        let blends = matfx::material_get_dual_blend_modes(&m);
        if matches!(fx, Effects::Dual | Effects::DualUvTransform) {
            assert_eq!(blends, Some((5, 6)));
        } else {
            assert_eq!(blends, None);
        }
        let uv = matfx::material_get_uv_transform_matrices(&m);
        if matches!(fx, Effects::UvTransform | Effects::DualUvTransform) {
            assert_eq!(uv, Some((None, None)), "matrices NULL = identity");
        } else {
            assert_eq!(uv, None);
        }
    }
    assert_eq!(Effects::from_raw(7), None);
}

/// MatFX AT-1: switching BUMPMAP → ENVMAP drops the bump textures; setting the same effect
/// again keeps the data; NULL clears it.
#[test]
fn matfx_at_1_switch_releases_old_data() {
    let mut m = Material::new(LibraryId::DEFAULT);
    matfx::material_set_effects(&mut m, Effects::BumpMap);
    matfx::material_setup_bump_map(
        &mut m,
        Some(Texture::new("bump", LibraryId::DEFAULT)),
        None,
        0.5,
    )
    .unwrap();
    matfx::material_set_effects(&mut m, Effects::BumpMap);
    let b = matfx::material_data(&m).unwrap().bump_map().unwrap();
    assert_eq!(b.bump_texture.as_ref().unwrap().name.text(), "bump");
    matfx::material_set_effects(&mut m, Effects::EnvMap);
    let d = matfx::material_data(&m).unwrap();
    assert!(d.bump_map().is_none());
    assert!(d.env_map().unwrap().texture.is_none());
    assert!(
        matfx::material_setup_bump_map(&mut m, None, None, 1.0).is_err(),
        "no bump pass"
    );
    matfx::material_set_effects(&mut m, Effects::Null);
    assert_eq!(matfx::material_get_effects(&m), Effects::Null);
}

/// MatFX AT-4 (§3.1.3): Get(Set(0.77)) = 0.77, stored negated internally, streamed as the
/// user value's f32 bytes.
#[test]
fn matfx_at_4_bump_coefficient_symmetry() {
    let e = engine();
    let mut m = Material::new(LibraryId::DEFAULT);
    matfx::material_set_effects(&mut m, Effects::BumpMap);
    matfx::material_set_bump_map_coefficient(&mut m, 0.77).unwrap();
    assert_eq!(matfx::material_get_bump_map_coefficient(&m), Some(0.77));
    let b = matfx::material_data(&m).unwrap().bump_map().unwrap();
    assert_eq!(b.internal_coefficient(), -0.77);
    let body = matfx_body(&m, &e).unwrap();
    let mut want = le(&[1, 1]);
    want.extend_from_slice(&0.77f32.to_le_bytes());
    want.extend(le(&[0, 0, 0]));
    assert_eq!(
        body, want,
        "effects 1 | bump: coef, no bumped, no bump | NULL"
    );
}

/// MatFX AT-5 (§4.1): DUAL with (5, 6) and no texture streams the 24 bytes
/// `04 | 04 05 06 00 | 00`; UVTRANSFORM streams `05 | 05 | 00` (matrices are not streamed);
/// NULL streams nothing.
#[test]
fn matfx_at_5_golden_bytes() {
    let e = engine();
    let mut m = Material::new(LibraryId::DEFAULT);
    matfx::material_set_effects(&mut m, Effects::Dual);
    assert_eq!(matfx_body(&m, &e).unwrap(), le(&[4, 4, 5, 6, 0, 0]));
    let mut m = Material::new(LibraryId::DEFAULT);
    matfx::material_set_effects(&mut m, Effects::UvTransform);
    matfx::material_set_uv_transform_matrices(&mut m, Some(UvMatrix::translation(0.5, 0.0)), None)
        .unwrap();
    assert_eq!(matfx_body(&m, &e).unwrap(), le(&[5, 5, 0]));
    let mut m = Material::new(LibraryId::DEFAULT);
    matfx::material_set_effects(&mut m, Effects::DualUvTransform);
    assert_eq!(matfx_body(&m, &e).unwrap(), le(&[6, 5, 4, 5, 6, 0]));
    let mut m = Material::new(LibraryId::DEFAULT);
    matfx::material_set_effects(&mut m, Effects::Null);
    assert_eq!(matfx_body(&m, &e), None, "no chunk for NULL");
}

/// MatFX AT-5: every effect, with textures where it has them, reads back into equal data
/// and writes back byte-identically.
#[test]
fn matfx_at_5_round_trip_every_effect() {
    let e = engine();
    let tex = |n: &str| Texture::new(n, LibraryId::DEFAULT);
    for fx in [
        Effects::BumpMap,
        Effects::EnvMap,
        Effects::BumpEnvMap,
        Effects::Dual,
        Effects::UvTransform,
        Effects::DualUvTransform,
    ] {
        let mut m = Material::new(LibraryId::DEFAULT);
        matfx::material_set_effects(&mut m, fx);
        let d = matfx::material_data_mut(&mut m).unwrap();
        if let Some(b) = d.bump_map_mut() {
            b.coefficient = -2.5;
            b.bumped_texture = Some(tex("bbausmep"));
            b.bump_texture = Some(tex("bump"));
        }
        if let Some(env) = d.env_map_mut() {
            env.coefficient = 0.25;
            env.use_frame_buffer_alpha = true;
            env.texture = Some(tex("chrome"));
        }
        if let Some(dual) = d.dual_mut() {
            dual.src_blend = blend::ZERO;
            dual.dst_blend = blend::SRC_COLOR;
            dual.texture = Some(tex("decal"));
        }
        let bytes = write_material(&m, &e);
        let (back, diags) = read_material(&bytes, &e);
        assert!(diags.iter().all(|d| !d.invalid), "{fx:?}: {diags:?}");
        let b = matfx::material_data(&back).expect("typed");
        assert_eq!(b.effects, fx);
        if let Some(bm) = b.bump_map() {
            assert_eq!(bm.coefficient, -2.5);
            assert_eq!(bm.bumped_texture.as_ref().unwrap().name.text(), "bbausmep");
            assert_eq!(bm.bump_texture.as_ref().unwrap().name.text(), "bump");
        }
        if let Some(env) = b.env_map() {
            assert_eq!(env.coefficient, 0.25);
            assert!(env.use_frame_buffer_alpha);
            assert_eq!(env.texture.as_ref().unwrap().name.text(), "chrome");
        }
        if let Some(dual) = b.dual() {
            assert_eq!((dual.src_blend, dual.dst_blend), (1, 3));
            assert_eq!(dual.texture.as_ref().unwrap().name.text(), "decal");
        }
        assert_eq!(write_material(&back, &e), bytes, "{fx:?}");
    }
}

/// §4.1 env pass layout: `02 | 02 coef fbAlpha hasTex [Texture] | 00`, the texture a full
/// 0x06 chunk.
#[test]
fn env_map_stream_layout() {
    let e = engine();
    let mut m = Material::new(LibraryId::DEFAULT);
    matfx::material_set_effects(&mut m, Effects::EnvMap);
    matfx::material_setup_env_map(
        &mut m,
        Texture::new("env", LibraryId::DEFAULT),
        None,
        false,
        0.5,
    )
    .unwrap();
    let body = matfx_body(&m, &e).unwrap();
    assert_eq!(&body[0..8], &le(&[2, 2])[..]);
    assert_eq!(&body[8..12], &0.5f32.to_le_bytes());
    assert_eq!(&body[12..20], &le(&[0, 1])[..]);
    assert_eq!(&body[20..24], &6u32.to_le_bytes(), "texture chunk");
    let tsize = u32::from_le_bytes(body[24..28].try_into().unwrap()) as usize;
    assert_eq!(
        body.len(),
        20 + 12 + tsize + 4,
        "texture then the NULL slot"
    );
    assert_eq!(&body[body.len() - 4..], &[0, 0, 0, 0]);
}

/// MatFX AT-6 (stream part, §1.1.4): an enabled atomic writes `01 00 00 00`; one never
/// enabled writes no MatFX chunk.
#[test]
fn matfx_at_6_atomic_enable_flag() {
    let mut a = Atomic::new(0, 0, LibraryId::DEFAULT);
    assert!(!matfx::atomic_query_effects(&a));
    assert!(a.extension.entry(MATFX_PLUGIN_ID).is_none());
    matfx::atomic_enable_effects(&mut a);
    assert!(matfx::atomic_query_effects(&a));
    let codec = matfx::MatFxObjectCodec;
    let mut w = Writer::new();
    let d = a.extension.get::<MatFxObject>().unwrap();
    assert!(rw_core::plugin::StreamCodec::<Atomic>::write(&codec, d, &a, &mut w).unwrap());
    assert_eq!(w.into_bytes(), [1, 0, 0, 0]);
    let off = MatFxObject::default();
    let mut w = Writer::new();
    assert!(!rw_core::plugin::StreamCodec::<Atomic>::write(&codec, &off, &a, &mut w).unwrap());
    assert!(w.is_empty());
}

/// The corpus: every MatFX chunk (materials, atomics, world sectors) is decoded and writes
/// back byte-identically; the SDK uvanim files have effect UVTRANSFORM and MatFX enabled on
/// their atomics and sectors.
#[test]
fn corpus_matfx_chunks_typed_and_byte_identical() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let e = engine();
    let (mut mats, mut objs) = (0, 0);
    for p in rw_corpus::files(&root) {
        let bytes = std::fs::read(&p).unwrap();
        let read = RwFile::read(&bytes, &e).unwrap();
        let typed = |ext: &rw_core::plugin::Extension| {
            ext.entry(MATFX_PLUGIN_ID)
                .map(|en| matches!(en.data, ExtData::Typed(_)))
        };
        for o in &read.file.objects {
            match o {
                Object::Clump(c) => {
                    for g in c.geometries() {
                        for m in &g.materials.materials {
                            if let Some(t) = typed(&m.extension) {
                                assert!(t, "{}", p.display());
                                assert_eq!(matfx::material_get_effects(m), Effects::UvTransform);
                                mats += 1;
                            }
                        }
                    }
                    for a in &c.atomics {
                        if let Some(t) = typed(&a.extension) {
                            assert!(t && matfx::atomic_query_effects(a), "{}", p.display());
                            objs += 1;
                        }
                    }
                }
                Object::World(w) => {
                    for m in w.materials() {
                        if let Some(t) = typed(&m.extension) {
                            assert!(t, "{}", p.display());
                            mats += 1;
                        }
                    }
                    for s in w.world_sectors() {
                        if let Some(t) = typed(&s.extension) {
                            assert!(t && matfx::world_sector_query_effects(s));
                            objs += 1;
                        }
                    }
                }
                _ => {}
            }
        }
        assert_eq!(read.file.to_bytes(&e).unwrap(), bytes, "{}", p.display());
    }
    assert_eq!(mats, 4, "tunnel 1, tunalpha 2, lavawrld 1");
    assert!(objs >= 3, "MatFX atomics and sectors: {objs}");
}

/// Hostile MatFX bodies — effect 0 or 7, pass kind 3, a flag of 2, a missing texture chunk,
/// a truncated body — fail to decode, stay raw and write back byte for byte.
#[test]
fn hostile_matfx_bodies_stay_raw() {
    let e = engine();
    let mut m = Material::new(LibraryId::DEFAULT);
    matfx::material_set_effects(&mut m, Effects::Dual);
    let good = write_material(&m, &e);
    let at = good
        .windows(4)
        .position(|w| w == 0x120u32.to_le_bytes())
        .unwrap()
        + 12;
    let patch = |off: usize, v: u32| {
        let mut b = good.clone();
        b[at + off..at + off + 4].copy_from_slice(&v.to_le_bytes());
        b
    };
    for bad in [
        patch(0, 0),
        patch(0, 7),
        patch(4, 3),
        patch(16, 2),
        patch(16, 1),
    ] {
        let (back, diags) = read_material(&bad, &e);
        assert!(back.extension.raw(MATFX_PLUGIN_ID).is_some(), "kept raw");
        assert!(diags.iter().any(|d| d.invalid));
        assert_eq!(write_material(&back, &e), bad);
    }
    // A codec given a truncated body errors instead of panicking.
    let codec = MatFxMaterialCodec::default();
    let body = le(&[4, 4, 5, 6, 0, 0]);
    for cut in 0..body.len() {
        let mut r = Reader::new(&body[..cut], 0);
        let mut ctx = ReadCtx::new(&e);
        assert!(codec.read_body(&mut r, &mut ctx).is_err(), "cut {cut}");
    }
    let mut r = Reader::new(&body, 0);
    let mut ctx = ReadCtx::new(&e);
    let d: MatFxMaterial = codec.read_body(&mut r, &mut ctx).unwrap();
    assert!(matches!(d.passes[0], Pass::Dual(_)));
}

/// World sectors: RpMatFXWorldSectorEnableEffects / QueryEffects.
#[test]
fn world_sector_enable() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let e = Engine::default();
    let bytes = rw_corpus::read(&root, "rwsdk37/examples/collis2/models/world.bsp");
    let mut read = RwFile::read(&bytes, &e).unwrap();
    let w = read.file.world_mut().unwrap();
    let mut sectors = w.root.world_sectors_mut();
    let s = &mut sectors[0];
    assert!(!matfx::world_sector_query_effects(s));
    matfx::world_sector_enable_effects(s);
    assert!(matfx::world_sector_query_effects(s));
}

/// MatFX AT-2 (§3.1.2): "base" + "bump" → "bbausmep"; "ab" + "wxyz" → "awbxyz"; two
/// 20-character names → 30 characters; no base with bump "bump" → "bbuummpp".
#[test]
fn matfx_at_2_bumped_name() {
    assert_eq!(
        matfx::gen_bumped_texture_name(Some("base"), "bump"),
        "bbausmep"
    );
    assert_eq!(matfx::gen_bumped_texture_name(Some("ab"), "wxyz"), "awbxyz");
    let a = "abcdefghijklmnopqrst";
    let b = "ABCDEFGHIJKLMNOPQRST";
    let n = matfx::gen_bumped_texture_name(Some(a), b);
    assert_eq!(n.len(), 30);
    assert!(n.starts_with("aAbBcC"));
    assert_eq!(matfx::gen_bumped_texture_name(None, "bump"), "bbuummpp");
}

/// §2.1 setters and getters of each pass, and their errors on an effect without that pass.
#[test]
fn pass_setters_and_getters() {
    use rw_core::frame::FrameId;
    let t = |n: &str| Texture::new(n, LibraryId::DEFAULT);
    let mut m = Material::new(LibraryId::DEFAULT);
    matfx::material_set_effects(&mut m, Effects::BumpEnvMap);
    matfx::material_set_bump_map_texture(&mut m, Some(t("bump"))).unwrap();
    matfx::material_set_bump_map_frame(&mut m, Some(FrameId(3))).unwrap();
    assert_eq!(
        matfx::material_get_bump_map_texture(&m)
            .unwrap()
            .name
            .text(),
        "bump"
    );
    assert!(matfx::material_get_bump_map_bumped_texture(&m).is_none());
    assert_eq!(matfx::material_get_bump_map_frame(&m), Some(FrameId(3)));
    matfx::material_set_env_map_texture(&mut m, t("env")).unwrap();
    matfx::material_set_env_map_frame(&mut m, Some(FrameId(1))).unwrap();
    matfx::material_set_env_map_frame_buffer_alpha(&mut m, true).unwrap();
    matfx::material_set_env_map_coefficient(&mut m, 0.6).unwrap();
    assert_eq!(
        matfx::material_get_env_map_texture(&m).unwrap().name.text(),
        "env"
    );
    assert_eq!(matfx::material_get_env_map_frame(&m), Some(FrameId(1)));
    assert_eq!(
        matfx::material_get_env_map_frame_buffer_alpha(&m),
        Some(true)
    );
    assert_eq!(matfx::material_get_env_map_coefficient(&m), Some(0.6));
    assert!(matfx::material_set_dual_texture(&mut m, t("d")).is_err());
    assert!(matfx::material_set_dual_blend_modes(&mut m, 1, 2).is_err());
    assert!(matfx::material_set_uv_transform_matrices(&mut m, None, None).is_err());
    matfx::material_set_effects(&mut m, Effects::DualUvTransform);
    matfx::material_set_dual_texture(&mut m, t("d")).unwrap();
    matfx::material_set_dual_blend_modes(&mut m, blend::ONE, blend::ONE).unwrap();
    assert_eq!(
        matfx::material_get_dual_texture(&m).unwrap().name.text(),
        "d"
    );
    assert_eq!(matfx::material_get_dual_blend_modes(&m), Some((2, 2)));
    let s = UvMatrix::scale(2.0, 2.0);
    matfx::material_set_uv_transform_matrices(&mut m, None, Some(s)).unwrap();
    assert_eq!(
        matfx::material_get_uv_transform_matrices(&m),
        Some((None, Some(s)))
    );
    assert!(matfx::material_set_env_map_coefficient(&mut m, 1.0).is_err());
}
