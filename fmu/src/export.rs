//! The macros that give a model its FMI functions: [`export_fmu!`](crate::export_fmu) in
//! the model's crate (its tests and benches call them; the tokens are computed when first
//! needed), and [`export_symbols!`](crate::export_symbols) in the FMU's shared library,
//! with the tokens fixed when the library was built, under the C names an importer
//! resolves. Both expand the lists of [`fmi2_functions!`](crate::fmi2_functions) and
//! [`fmi3_functions!`](crate::fmi3_functions): one library serves both standards.

/// In a model's crate: every function of [`fmi2_functions!`](crate::fmi2_functions) and
/// [`fmi3_functions!`](crate::fmi3_functions) as a `pub unsafe extern "C" fn` of the crate
/// (not exported from a shared library: the names stay mangled), forwarding to
/// [`crate::api`] and [`crate::fmi3`]; `fmu_description()` (its tokens computed from the
/// table on first use), `vr()`, `fmu_state_of()` and `fmu3_state_of()` for the model's
/// own tests.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        /// The model's description, built once per process and never changed; its GUID is
        /// computed from the table (the shared library has it fixed at build time).
        pub fn fmu_description() -> &'static $crate::Description {
            static DESCRIPTION: ::std::sync::OnceLock<$crate::Description> = ::std::sync::OnceLock::new();
            DESCRIPTION.get_or_init(|| $crate::Description::computed($crate::model_info::<$model>()))
        }

        /// The value reference of the variable called `name`; panics (at compile time in a
        /// `const`) if there is none.
        pub const fn vr(name: &str) -> u32 {
            match $crate::value_reference::<$model>(name) {
                Some(vr) => vr,
                None => panic!("the model has no variable of that name"),
            }
        }

        /// The state-machine state of one of this FMU's instances (None for NULL, freed or
        /// foreign pointers); for tests of the export layer.
        ///
        /// # Safety
        /// `component` must be NULL or a pointer returned by this FMU's fmi2Instantiate.
        pub unsafe fn fmu_state_of(component: $crate::ffi::fmi2Component) -> Option<$crate::State> {
            // SAFETY: the caller passes NULL or one of this FMU's instances.
            unsafe { $crate::api::state_of::<$model>(component) }
        }

        /// As [`fmu_state_of`], for an instance made by fmi3InstantiateCoSimulation.
        ///
        /// # Safety
        /// `instance` must be NULL or a pointer returned by one of this FMU's instantiate functions.
        pub unsafe fn fmu3_state_of(instance: $crate::fmi3::ffi::fmi3Instance) -> Option<$crate::State> {
            // SAFETY: the caller passes NULL or one of this FMU's instances.
            unsafe { $crate::fmi3::state_of::<$model>(instance) }
        }

        $crate::fmi2_functions! {
            callback = [$crate::__fmi2_functions_of]
            context = [$model, fmu_description, allow(non_snake_case)]
        }
        $crate::fmi3_functions! {
            callback = [$crate::__fmi3_functions_of]
            context = [$model, fmu_description, allow(non_snake_case)]
        }
    };
}

/// In an FMU's shared library (a `cdylib` crate of its own): every function of
/// [`fmi2_functions!`](crate::fmi2_functions) and [`fmi3_functions!`](crate::fmi3_functions)
/// as a `#[no_mangle] extern "C"` symbol, with the tokens its build script wrote
/// ([`crate::build::library`]):
///
/// ```ignore
/// fmu::export_symbols!(plant_fmu::PneumaticActuator, include!(concat!(env!("OUT_DIR"), "/tokens.rs")));
/// ```
///
/// Instantiation compares the importer's GUID or instantiationToken with these and writes
/// no model description.
#[macro_export]
macro_rules! export_symbols {
    ($model:ty, $tokens:expr) => {
        /// The model's description with the tokens fixed when this library was built.
        fn fmu_description() -> &'static $crate::Description {
            const TOKENS: $crate::Tokens = $tokens;
            static DESCRIPTION: ::std::sync::OnceLock<$crate::Description> = ::std::sync::OnceLock::new();
            DESCRIPTION.get_or_init(|| $crate::Description::new($crate::model_info::<$model>(), TOKENS))
        }

        $crate::fmi2_functions! {
            callback = [$crate::__fmi2_functions_of]
            context = [$model, fmu_description, no_mangle]
        }
        $crate::fmi3_functions! {
            callback = [$crate::__fmi3_functions_of]
            context = [$model, fmu_description, no_mangle]
        }
    };
}

/// The functions of [`export_fmu!`] and [`export_symbols!`], one per row of
/// [`fmi2_functions!`](crate::fmi2_functions): global ones get the model's description,
/// instance ones the instance; `$attribute` is `no_mangle` for the shared library.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_functions_of {
    (
        context { $model:ty, $description:ident, $attribute:meta }
        global { $($g_name:ident $g_api:ident ($($g_arg:ident: $g_type:ty),*) -> $g_return:ty;)* }
        instance { $($variant:ident $i_name:ident $i_api:ident ($($i_arg:ident: $i_type:ty),*) -> $i_return:ty;)* }
    ) => {
        #[allow(non_snake_case)]
        mod fmi2_functions {
            use super::*;
            #[allow(unused_imports)]
            use ::std::os::raw::{c_char, c_int};
            #[allow(unused_imports)]
            use $crate::ffi::*;

            $(
                #[$attribute]
                pub unsafe extern "C" fn $g_name($($g_arg: $g_type),*) -> $g_return {
                    // SAFETY: the importer's arguments go unchanged to the layer's body of
                    // this function, whose contract is the FMI 2.0 one of the C function.
                    unsafe { $crate::api::$g_api::<$model>($description(), $($g_arg),*) }
                }
            )*
            $(
                #[$attribute]
                pub unsafe extern "C" fn $i_name($($i_arg: $i_type),*) -> $i_return {
                    // SAFETY: as above; the body checks the instance pointer first.
                    unsafe { $crate::api::$i_api::<$model>($($i_arg),*) }
                }
            )*
        }
        pub use fmi2_functions::*;
    };
}

/// As [`__fmi2_functions_of`], for the rows of [`fmi3_functions!`](crate::fmi3_functions):
/// the `refused` rows all forward to [`crate::fmi3::refuse`].
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_functions_of {
    (
        context { $model:ty, $description:ident, $attribute:meta }
        global { $($g_name:ident $g_api:ident ($($g_arg:ident: $g_type:ty),*) -> $g_return:ty;)* }
        instance { $($variant:ident $i_name:ident $i_api:ident ($($i_arg:ident: $i_type:ty),*) -> $i_return:ty;)* }
        refused {
            $($r_variant:ident $r_name:ident $r_api:ident (
                $r_instance:ident: $r_instance_type:ty $(, $r_arg:ident: $r_type:ty)*
            ) -> $r_return:ty;)*
        }
    ) => {
        #[allow(non_snake_case)]
        mod fmi3_functions {
            use super::*;
            #[allow(unused_imports)]
            use ::std::os::raw::c_char;
            #[allow(unused_imports)]
            use $crate::fmi3::ffi::*;

            $(
                #[$attribute]
                pub unsafe extern "C" fn $g_name($($g_arg: $g_type),*) -> $g_return {
                    // SAFETY: the importer's arguments go unchanged to the layer's body of
                    // this function, whose contract is the FMI 3.0 one of the C function.
                    unsafe { $crate::fmi3::$g_api::<$model>($description(), $($g_arg),*) }
                }
            )*
            $(
                #[$attribute]
                pub unsafe extern "C" fn $i_name($($i_arg: $i_type),*) -> $i_return {
                    // SAFETY: as above; the body checks the instance pointer first.
                    unsafe { $crate::fmi3::$i_api::<$model>($($i_arg),*) }
                }
            )*
            $(
                #[$attribute]
                #[allow(unused_variables)]
                pub unsafe extern "C" fn $r_name($r_instance: $r_instance_type $(, $r_arg: $r_type)*) -> $r_return {
                    // SAFETY: only the instance pointer is used, checked first.
                    unsafe { $crate::fmi3::refuse::<$model>($r_instance, $crate::fmi3::Function::$r_variant) }
                }
            )*
        }
        pub use fmi3_functions::*;
    };
}
