//! The thread model, checked at compile time: simulations, scenes and kinematics move between
//! and are shared across threads (vector environments, rayon); a renderer, which owns an OpenGL
//! context current on the thread that made it, is neither `Send` nor `Sync`.

use imitgym_sim::{MjKinematics, Scene, Simulation};

const fn assert_send_sync<T: Send + Sync>() {}

const _: () = assert_send_sync::<Simulation>();
const _: () = assert_send_sync::<Scene>();
const _: () = assert_send_sync::<MjKinematics>();

/// `static_assertions::assert_not_impl_any!`, by hand: for a `T` that is `Send`, both impls
/// below apply and `<T as NotSend<_>>::CHECK` is ambiguous, which does not compile.
#[cfg(feature = "render")]
mod not_send {
    pub trait NotSend<Marker> {
        const CHECK: () = ();
    }
    impl<T: ?Sized> NotSend<()> for T {}
    pub struct IsSend;
    impl<T: ?Sized + Send> NotSend<IsSend> for T {}

    pub trait NotSync<Marker> {
        const CHECK: () = ();
    }
    impl<T: ?Sized> NotSync<()> for T {}
    pub struct IsSync;
    impl<T: ?Sized + Sync> NotSync<IsSync> for T {}
}

#[cfg(feature = "render")]
const _: () = <imitgym_sim::render::Renderer as not_send::NotSend<_>>::CHECK;
#[cfg(feature = "render")]
const _: () = <imitgym_sim::render::Renderer as not_send::NotSync<_>>::CHECK;

/// The checks above are compile-time; this makes the file a visible test.
#[test]
fn simulations_are_send_and_sync_and_renderers_are_neither() {}
