//! Downcasting support for plugin trait objects.
//!
//! Every plugin trait has [`AsAny`] as a supertrait, implemented for every
//! `'static` type, so plugin authors write nothing for it. The engine uses it
//! to recognise built-in plugins behind a `Box<dyn Trait>` and run them
//! through a monomorphised, inlined code path.

use std::any::Any;

/// Gives `&dyn Any` for any `'static` value; blanket-implemented.
pub trait AsAny: Any {
    /// `self` as `&dyn Any`. Call it on the trait object (`(*boxed).as_any()`),
    /// not on the `Box`, which is itself `Any`.
    fn as_any(&self) -> &dyn Any;
}

impl<T: Any> AsAny for T {
    fn as_any(&self) -> &dyn Any {
        self
    }
}
