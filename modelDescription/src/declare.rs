//! Declaring a model's variables once: [`variables!`](crate::variables) turns one row per
//! field into the Rust struct, its defaults, the variables of the model description
//! (name, type, unit, range, start value, description) and the code that reads the
//! struct from an FMU's value store, writes it back and checks each field's range.
//!
//! A model declares three such structs, its inputs, outputs and parameters; the FMI layer
//! puts their variables one after the other into the FMU's table (inputs, then outputs,
//! then parameters, value references counting up from 0 in that order).
//!
//! The types the rows are made of are in `field.rs`.

use crate::field::Spec;

/// Declares a struct whose fields are FMU variables of one causality, one row per field:
///
/// ```
/// use model_description::{variables, VariableGroup};
/// variables! {
///     /// Parameters of a load.
///     #[derive(Clone, Debug, PartialEq)]
///     pub struct Load as parameters with names LoadNames {
///         /// Weighed with the pulleys.
///         pub mass: f64 = 37.0 => "load.m" .quantity(Mass).above(0.0), "Moving mass m, > 0";
///         pub braked: bool = false => "load.braked", "A friction brake acts on the load";
///     }
/// }
/// assert_eq!(Load::default().mass, 37.0);
/// assert_eq!(Load::NAMES.mass, "load.m");
/// assert!(Load { mass: 0.0, ..Load::default() }.check_ranges().is_err());
/// ```
///
/// A row is `field: Type = start => "fmu.name" .property(...)..., "description";`:
/// * `Type` is any [`FieldType`](crate::FieldType) (`f64`, `i32`, `bool`, `String`, an [`integer_enum!`](crate::integer_enum));
/// * `= start` is the default of the field and the start value of the variable (required
///   for `parameters` and `inputs`, which implement `Default`; optional for `outputs`);
/// * the properties are the builder methods of [`Spec`]: `quantity(Position)` (the
///   variants of [`Quantity`](crate::Quantity) are in scope), `range(lo, hi)`, `min(lo)`, `above(lo)`,
///   `max(hi)`, `below(hi)`, `discrete()`, `constant()`, `tunable()` (parameters);
///   `feedthrough(&[inputs])`, `initial_feedthrough(&[inputs])`, `constant_at_start()`
///   (outputs: what ModelStructure says they depend on, by their names, best given by
///   field as `Inputs::NAMES.field`; by default no input at a communication point and
///   only the parameters in Initialization Mode);
/// * the description goes into the XML and the documentation page, and heads the
///   field's rustdoc, followed by the row's own doc comments.
///
/// A row can also embed a whole group declared with `variables!` of the same kind:
/// `field: Group => group "prefix.";`. Its variables take the group's place in the table
/// (in its order), the field holds the group's struct (its `Default` is the group's), and
/// reading, writing and the checks go through the group's own. Every name of the group
/// must start with the prefix (checked at compile time), so a group's rows still carry
/// their full FMU names and a model that only knows the group can name its variables:
///
/// ```
/// use model_description::{variables, VariableGroup};
/// variables! {
///     #[derive(Clone, Debug, PartialEq)]
///     pub struct Gas as parameters with names GasNames {
///         pub temperature: f64 = 293.0 => "gas.T" .quantity(Temperature).above(0.0), "Gas temperature";
///     }
/// }
/// variables! {
///     #[derive(Clone, Debug, PartialEq)]
///     pub struct Plant as parameters {
///         pub mass: f64 = 37.0 => "load.m" .quantity(Mass).above(0.0), "Moving mass";
///         pub gas: Gas => group "gas.";
///     }
/// }
/// let names: Vec<_> = Plant::SPECS.iter().map(|s| s.name).collect();
/// assert_eq!(names, ["load.m", "gas.T"]);
/// assert_eq!(Plant::default().gas.temperature, 293.0);
/// let cold = Plant { gas: Gas { temperature: 0.0 }, ..Plant::default() };
/// assert_eq!(cold.check_ranges().unwrap_err().name, Gas::NAMES.temperature);
/// ```
///
/// The kind after `as` is `parameters`, `inputs` or `outputs`. `with names N` also
/// declares a struct `N` of the FMU names of the variable rows (`Struct::NAMES.field`;
/// a group's are its own `Group::NAMES`), for messages of the rules that span several
/// fields and for ModelStructure dependencies.
#[macro_export]
macro_rules! variables {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident as $kind:ident $(with names $names:ident)? { $($body:tt)* }
    ) => {
        $crate::__variables_rows! { [[$(#[$meta])*] [$vis] $name $kind [$($names)?]] [] [] $($body)* }
    };
}

/// Reads the rows of [`variables!`](crate::variables) one at a time into `[kind attributes
/// visibility field type details]` (kind `leaf` or `group`), and the variable rows also
/// into the list of names; then generates.
#[doc(hidden)]
#[macro_export]
macro_rules! __variables_rows {
    (
        $head:tt [$($rows:tt)*] [$($named:tt)*]
        $(#[$field_meta:meta])* $field_vis:vis $field:ident : $type:ty => group $prefix:literal ;
        $($rest:tt)*
    ) => {
        $crate::__variables_rows! {
            $head
            [$($rows)* [group [
                #[doc = concat!("The `", $prefix, "*` group.")]
                #[doc = ""]
                $(#[$field_meta])*
            ] [$field_vis] $field [$type] [$prefix]]]
            [$($named)*]
            $($rest)*
        }
    };
    (
        $head:tt [$($rows:tt)*] [$($named:tt)*]
        $(#[$field_meta:meta])* $field_vis:vis $field:ident : $type:ty $(= $start:expr)? => $var_name:literal
            $(. $property:ident ( $($argument:expr),* ))* , $description:literal ;
        $($rest:tt)*
    ) => {
        $crate::__variables_rows! {
            $head
            [$($rows)* [leaf [
                #[doc = concat!("`", $var_name, "`: ", $description, ".")]
                #[doc = ""]
                $(#[$field_meta])*
            ] [$field_vis] $field [$type] [[$($start)?] $var_name [$(. $property ( $($argument),* ))*] $description]]]
            [$($named)* $field $var_name;]
            $($rest)*
        }
    };
    ([[$(#[$meta:meta])*] [$vis:vis] $name:ident $kind:ident [$($names:ident)?]] [$($rows:tt)*] [$($named:tt)*]) => {
        $crate::__variables_generate! { [$(#[$meta])*] [$vis] $name $kind $($rows)* }
        $crate::__variables_names!([$($names)?] $name { $($named)* });
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __variables_generate {
    (
        [$(#[$meta:meta])*] [$vis:vis] $name:ident $kind:ident
        $([$row_kind:ident [$(#[$field_meta:meta])*] [$field_vis:vis] $field:ident [$type:ty] $details:tt])*
    ) => {
        $(#[$meta])*
        $vis struct $name {
            $(
                $(#[$field_meta])*
                $field_vis $field: $type,
            )*
        }

        $crate::__variables_default!($kind $name { $($field $crate::__variables_row!(start_field $row_kind $field [$type] $details);)* });

        $($crate::__variables_row!(check_group $row_kind [$type] $details $kind);)*

        impl $crate::VariableGroup for $name {
            const CAUSALITY: $crate::Causality = $crate::__variables_causality!($kind);
            const SPECS: &'static [$crate::Spec] = {
                const PARTS: &[&[$crate::Spec]] = &[$($crate::__variables_row!(specs $row_kind [$type] $details),)*];
                const N: usize = $crate::declare::total_len(PARTS);
                const ALL: [$crate::Spec; N] = $crate::declare::flatten(PARTS);
                &ALL
            };

            fn start_values() -> Vec<Option<$crate::Value>> {
                let mut starts = Vec::with_capacity(Self::SPECS.len());
                $(starts.extend($crate::__variables_row!(starts $row_kind [$type] $details));)*
                starts
            }

            #[inline]
            fn read<S: $crate::ValueSource + ?Sized>(
                source: &S,
                first: u32,
            ) -> Result<Self, $crate::range::ParamError> {
                $crate::__variables_offsets!($($field [$crate::__variables_row!(size $row_kind [$type])])*);
                Ok($name {
                    $($field: $crate::__variables_row!(read $row_kind [$type] source, first + Offset::$field as u32, Offset::$field as usize),)*
                })
            }

            #[inline]
            fn write<S: $crate::ValueSink + ?Sized>(&self, sink: &mut S, first: u32) {
                $crate::__variables_offsets!($($field [$crate::__variables_row!(size $row_kind [$type])])*);
                $($crate::__variables_row!(write $row_kind [$type] &self.$field, sink, first + Offset::$field as u32);)*
            }

            #[inline]
            fn check_ranges(&self) -> Result<(), $crate::range::ParamError> {
                $crate::__variables_offsets!($($field [$crate::__variables_row!(size $row_kind [$type])])*);
                $($crate::__variables_row!(check_ranges $row_kind [$type] &self.$field, Offset::$field as usize);)*
                Ok(())
            }

            fn check_fixed_unchanged(&self, new: &Self) -> Result<(), $crate::range::ParamError> {
                $crate::__variables_offsets!($($field [$crate::__variables_row!(size $row_kind [$type])])*);
                $($crate::__variables_row!(check_fixed $row_kind [$type] &self.$field, &new.$field, Offset::$field as usize);)*
                Ok(())
            }
        }
    };
}

/// `enum Offset`: the value reference of each field relative to the struct's first (a
/// group field: of its first variable), from the number of variables of each row.
#[doc(hidden)]
#[macro_export]
macro_rules! __variables_offsets {
    ($($field:ident [$size:expr])*) => {
        #[allow(non_camel_case_types, dead_code)]
        enum Row { $($field,)* }
        const SIZES: &[u32] = &[$($size,)*];
        #[allow(non_camel_case_types, dead_code)]
        #[repr(u32)]
        enum Offset {
            $($field = $crate::declare::sum(SIZES, Row::$field as usize),)*
        }
    };
}

/// What one row contributes to each part of the generated code (`leaf`: one variable,
/// `group`: an embedded group).
#[doc(hidden)]
#[macro_export]
macro_rules! __variables_row {
    (start_field leaf $field:ident [$type:ty] [[$($start:expr)?] $($rest:tt)*]) => { $crate::__variables_required_start!($field $(= $start)?) };
    (start_field group $field:ident [$type:ty] $details:tt) => { <$type as Default>::default() };
    (check_group leaf [$type:ty] $details:tt $kind:ident) => {};
    (check_group group [$type:ty] [$prefix:literal] $kind:ident) => {
        const _: () = {
            assert!(
                $crate::declare::all_named_with(<$type as $crate::VariableGroup>::SPECS, $prefix),
                concat!("every variable of an embedded group must be named `", $prefix, "*`")
            );
            assert!(
                <$type as $crate::VariableGroup>::CAUSALITY as u8 == $crate::__variables_causality!($kind) as u8,
                "an embedded group must be of the same kind as the struct"
            );
        };
    };
    (specs leaf [$type:ty] [$start:tt $var_name:literal [$($property:tt)*] $description:literal]) => {{
        #[allow(unused_imports)]
        use $crate::Quantity::*;
        &[$crate::Spec::of::<$type>($var_name, $description) $($property)*]
    }};
    (specs group [$type:ty] $details:tt) => { <$type as $crate::VariableGroup>::SPECS };
    (starts leaf [$type:ty] [[$($start:expr)?] $($rest:tt)*]) => { [$crate::__variables_start!($type $(= $start)?)] };
    (starts group [$type:ty] $details:tt) => { <$type as $crate::VariableGroup>::start_values() };
    (size leaf [$type:ty]) => { 1 };
    (size group [$type:ty]) => { <$type as $crate::VariableGroup>::SPECS.len() as u32 };
    (read leaf [$type:ty] $source:ident, $vr:expr, $index:expr) => {
        <$type as $crate::FieldType>::read($source, $vr).map_err(|value| Self::SPECS[$index].unrepresentable(value))?
    };
    (read group [$type:ty] $source:ident, $vr:expr, $index:expr) => { <$type as $crate::VariableGroup>::read($source, $vr)? };
    (write leaf [$type:ty] $value:expr, $sink:ident, $vr:expr) => { <$type as $crate::FieldType>::write($value, $sink, $vr) };
    (write group [$type:ty] $value:expr, $sink:ident, $vr:expr) => { <$type as $crate::VariableGroup>::write($value, $sink, $vr) };
    (check_ranges leaf [$type:ty] $value:expr, $index:expr) => {
        if let Some(x) = <$type as $crate::FieldType>::number($value) {
            let spec = &Self::SPECS[$index];
            spec.range.check(spec.name, x)?;
        }
    };
    (check_ranges group [$type:ty] $value:expr, $index:expr) => { <$type as $crate::VariableGroup>::check_ranges($value)? };
    (check_fixed leaf [$type:ty] $old:expr, $new:expr, $index:expr) => {
        let spec = &Self::SPECS[$index];
        if spec.variability != Some($crate::Variability::Tunable) && $old != $new {
            return Err($crate::range::ParamError {
                name: spec.name,
                allowed: "no change after initialization (not tunable)".to_string(),
                value: <$type as $crate::FieldType>::number($new).unwrap_or(f64::NAN),
            });
        }
    };
    (check_fixed group [$type:ty] $old:expr, $new:expr, $index:expr) => {
        <$type as $crate::VariableGroup>::check_fixed_unchanged($old, $new)?
    };
}

/// Number of variables in `parts` (the rows of a [`variables!`](crate::variables) struct).
pub const fn total_len(parts: &[&[Spec]]) -> usize {
    let (mut n, mut i) = (0, 0);
    while i < parts.len() {
        n += parts[i].len();
        i += 1;
    }
    n
}

/// The variables of `parts` in order, as one array (`N` = [`total_len`]).
pub const fn flatten<const N: usize>(parts: &[&[Spec]]) -> [Spec; N] {
    let mut all = [Spec::of::<f64>("", ""); N];
    let (mut k, mut i) = (0, 0);
    while i < parts.len() {
        let mut j = 0;
        while j < parts[i].len() {
            all[k] = parts[i][j];
            k += 1;
            j += 1;
        }
        i += 1;
    }
    assert!(k == N, "the table has another length than its rows");
    all
}

/// The sum of `sizes[..n]`: the offset of row `n`.
pub const fn sum(sizes: &[u32], n: usize) -> u32 {
    let (mut total, mut i) = (0, 0);
    while i < n {
        total += sizes[i];
        i += 1;
    }
    total
}

/// Does every name in `specs` start with `prefix`?
pub const fn all_named_with(specs: &[Spec], prefix: &str) -> bool {
    let mut i = 0;
    while i < specs.len() {
        let (name, prefix) = (specs[i].name.as_bytes(), prefix.as_bytes());
        if name.len() <= prefix.len() {
            return false;
        }
        let mut j = 0;
        while j < prefix.len() {
            if name[j] != prefix[j] {
                return false;
            }
            j += 1;
        }
        i += 1;
    }
    true
}

#[doc(hidden)]
#[macro_export]
macro_rules! __variables_causality {
    (parameters) => {
        $crate::Causality::Parameter
    };
    (inputs) => {
        $crate::Causality::Input
    };
    (outputs) => {
        $crate::Causality::Output
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __variables_default {
    (outputs $name:ident { $($rows:tt)* }) => {};
    ($kind:ident $name:ident { $($field:ident $start:expr;)* }) => {
        impl Default for $name {
            fn default() -> Self {
                $name { $($field: $start,)* }
            }
        }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __variables_required_start {
    ($field:ident = $start:expr) => {
        $start
    };
    ($field:ident) => {
        compile_error!(concat!("`", stringify!($field), "` needs a default: `", stringify!($field), ": Type = value`"))
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __variables_start {
    ($type:ty = $start:expr) => {{
        let start: $type = $start;
        Some($crate::FieldType::to_value(&start))
    }};
    ($type:ty) => {
        None
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __variables_names {
    ([] $name:ident { $($rows:tt)* }) => {};
    ([$names:ident] $name:ident { $($field:ident $var_name:literal;)* }) => {
        #[doc = concat!("The FMU variable name of each field of [`", stringify!($name), "`].")]
        #[allow(dead_code)]
        pub struct $names {
            $(pub $field: &'static str,)*
        }

        impl $name {
            /// The FMU variable name of each field.
            pub const NAMES: $names = $names { $($field: $var_name,)* };
        }
    };
}

#[cfg(test)]
mod tests {
    use crate::field::{ValueVec, VariableGroup};
    use crate::range::{Bound, Range};
    use crate::units::Quantity;
    use crate::variable::{Causality, Value, ValueType, Variability};

    #[derive(Clone, Copy, Debug, PartialEq)]
    enum Colour {
        Red = 1,
        Blue = 3,
    }
    crate::integer_enum!(Colour { Red = 1, Blue = 3 });

    crate::variables! {
        #[derive(Clone, Debug, PartialEq)]
        struct Params as parameters with names ParamNames {
            /// Extra docs.
            gain: f64 = 2.0 => "block.gain" .quantity(Ratio).above(0.0).max(10.0), "Gain k";
            colour: Colour = Colour::Blue => "block.colour", "Colour";
            on: bool = true => "block.on", "Switch";
            count: i32 = 3 => "block.count" .range(0.0, 5.0), "Count";
            level: f64 = 1.0 => "block.level" .tunable(), "Level, tunable";
        }
    }

    crate::variables! {
        #[derive(Clone, Debug, PartialEq)]
        struct Outs as outputs {
            y: f64 => "block.y" .quantity(Position), "Output y";
            level: i32 => "block.level" .discrete(), "Level";
        }
    }

    crate::variables! {
        #[derive(Clone, Debug, PartialEq)]
        struct Inner as parameters with names InnerNames {
            depth: f64 = 0.5 => "outer.inner.depth" .range(0.0, 1.0), "Depth";
            steady: bool = false => "outer.inner.steady", "Steady";
        }
    }

    crate::variables! {
        #[derive(Clone, Debug, PartialEq)]
        struct Outer as parameters {
            before: i32 = 1 => "outer.before", "Before the group";
            inner: Inner => group "outer.inner.";
            after: f64 = 2.0 => "outer.after" .tunable(), "After the group";
        }
    }

    #[test]
    fn an_embedded_group_takes_its_place_in_the_table_and_its_checks() {
        let names: Vec<_> = Outer::variables(4).into_iter().map(|v| (v.value_reference, v.name)).collect();
        let expected = [(4, "outer.before"), (5, "outer.inner.depth"), (6, "outer.inner.steady"), (7, "outer.after")];
        assert_eq!(names, expected.map(|(vr, n)| (vr, n.to_string())));
        assert_eq!(Outer::default().inner, Inner::default());
        let changed = Outer { before: 3, inner: Inner { depth: 0.25, steady: true }, after: 5.0 };
        let mut store = ValueVec(vec![Value::Boolean(false); 4]);
        store.0.extend(ValueVec::starts::<Outer>().0);
        assert_eq!(Outer::read(&store, 4).unwrap(), Outer::default());
        changed.write(&mut store, 4);
        assert_eq!(store.0[5], Value::Real(0.25));
        assert_eq!(store.0[7], Value::Real(5.0));
        assert_eq!(Outer::read(&store, 4).unwrap(), changed);
        let deep = Outer { inner: Inner { depth: 2.0, steady: false }, ..changed.clone() };
        assert_eq!(deep.check_ranges().unwrap_err().name, Inner::NAMES.depth);
        let d = Outer::default();
        assert_eq!(d.check_fixed_unchanged(&Outer { after: 9.0, ..d.clone() }), Ok(()), "tunable");
        let e = d.check_fixed_unchanged(&Outer { inner: Inner { steady: true, ..Inner::default() }, ..d.clone() });
        assert_eq!(e.unwrap_err().name, "outer.inner.steady");
        assert_eq!(Outer::index_of("outer.after"), Some(3));
    }

    #[test]
    fn rows_give_the_struct_the_table_and_the_checks() {
        let d = Params::default();
        assert_eq!(d, Params { gain: 2.0, colour: Colour::Blue, on: true, count: 3, level: 1.0 });
        assert_eq!(d.check_fixed_unchanged(&Params { level: 5.0, ..d.clone() }), Ok(()), "tunable");
        assert_eq!(Params::NAMES.colour, "block.colour");
        let vars = Params::variables(10);
        assert_eq!(vars.iter().map(|v| v.value_reference).collect::<Vec<_>>(), [10, 11, 12, 13, 14]);
        assert_eq!(vars[4].variability, Variability::Tunable);
        assert_eq!(vars[0].name, "block.gain");
        assert_eq!(vars[0].quantity, Some(Quantity::Ratio));
        assert_eq!(vars[0].range, Range { lo: Bound::Open(0.0), hi: Bound::Closed(10.0) });
        assert_eq!(vars[0].variability, Variability::Fixed);
        assert_eq!(vars[1].value_type, ValueType::Integer);
        assert_eq!(vars[1].range, Range::closed(1.0, 3.0), "an enum's range is its discriminants");
        assert_eq!(vars[1].start, Some(Value::Integer(3)));
        assert_eq!(vars[2].start, Some(Value::Boolean(true)));
        assert_eq!(Params::index_of("block.count"), Some(3));
        assert!(d.check_ranges().is_ok());
        let e = Params { gain: 0.0, ..d.clone() }.check_ranges().unwrap_err();
        assert_eq!(e.to_string(), "block.gain = 0: allowed range (0, 10]");
        assert_eq!(Params { count: 6, ..d.clone() }.check_ranges().unwrap_err().name, "block.count");
        assert!(Params { gain: f64::NAN, ..d.clone() }.check_ranges().is_err());

        let tuned = Params { count: 4, ..d.clone() };
        assert_eq!(d.check_fixed_unchanged(&d), Ok(()));
        assert_eq!(d.check_fixed_unchanged(&tuned).unwrap_err().name, "block.count");

        let outs = Outs::variables(0);
        assert_eq!(outs[0].causality, Causality::Output);
        assert_eq!(outs[0].variability, Variability::Continuous);
        assert_eq!(outs[1].variability, Variability::Discrete);
        assert_eq!(outs[0].start, None);
    }

    #[test]
    fn read_and_write_go_through_the_value_references() {
        let mut store = ValueVec(vec![Value::Boolean(false); 2]);
        store.0.extend(ValueVec::starts::<Params>().0);
        let p = Params::read(&store, 2).unwrap();
        assert_eq!(p, Params::default());
        let changed = Params { gain: 7.5, colour: Colour::Red, on: false, count: 1, level: 0.5 };
        changed.write(&mut store, 2);
        assert_eq!(Params::read(&store, 2).unwrap(), changed);
        store.0[3] = Value::Integer(2);
        let e = Params::read(&store, 2).unwrap_err();
        assert_eq!(e.to_string(), "block.colour = 2: allowed range [1, 3]");
    }
}
