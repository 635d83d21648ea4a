//! The precision numbers are written at in tables (every CSV, leaves.jsonl, ground.asc's
//! values): seven significant digits. Every figure the tables hold is derived from books of
//! simulated droplets (sampling errors of a per cent or more), or from geometry given to
//! a micrometre; their 16th and 17th digits were float noise (`0.30000000000000004`).
//! Nothing reads a table back into a run: shards and sweeps pass books and figures, and
//! the Python package's data frames are parsed from the same bytes as the files.
//! summary.json, the VTK and PLY files and what one command writes for another keep every
//! bit.

use serde::ser::{self, Serialize, Serializer};
use std::fmt::Write;

/// Significant digits of a number in a table.
pub const SIGNIFICANT_DIGITS: usize = 7;

/// `v` rounded to [`SIGNIFICANT_DIGITS`] (decimal rounding of its exact value): the float
/// nearest that decimal, whose shortest form is the decimal itself. Zero and what is not
/// finite are kept.
pub fn carried(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let mut text = Stack::default();
    write!(text, "{v:.*e}", SIGNIFICANT_DIGITS - 1).expect("a float's exponent form fits");
    text.as_str().parse().expect("a formatted float parses")
}

/// `v` as a table writes it: [`carried`], in the shortest form that reads back to it (the
/// csv crate's, so a table built of strings reads as one serialised).
pub fn text(v: f64) -> String {
    ryu::Buffer::new().format(carried(v)).to_owned()
}

/// The exponent form of a float, on the stack: `-d.dddddde-308` at most.
#[derive(Default)]
struct Stack {
    bytes: [u8; 32],
    len: usize,
}

impl Stack {
    fn as_str(&self) -> &str {
        std::str::from_utf8(&self.bytes[..self.len]).expect("formatted ASCII")
    }
}

impl Write for Stack {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let end = self.len + s.len();
        self.bytes.get_mut(self.len..end).ok_or(std::fmt::Error)?.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

/// A row serialised with every float [`carried`], whatever the format (CSV, JSON lines).
pub struct Carried<'a, T: ?Sized>(pub &'a T);

impl<T: Serialize + ?Sized> Serialize for Carried<'_, T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(Rounding(s))
    }
}

/// Values that are not floats, handed on as they are.
macro_rules! forward_values {
    ($($method:ident: $ty:ty),*) => {$(
        fn $method(self, v: $ty) -> Result<S::Ok, S::Error> {
            self.0.$method(v)
        }
    )*};
}

/// A serializer that hands every float, at any depth, rounded to the one it wraps.
struct Rounding<S>(S);

impl<S: Serializer> Serializer for Rounding<S> {
    type Ok = S::Ok;
    type Error = S::Error;
    type SerializeSeq = Rounding<S::SerializeSeq>;
    type SerializeTuple = Rounding<S::SerializeTuple>;
    type SerializeTupleStruct = Rounding<S::SerializeTupleStruct>;
    type SerializeTupleVariant = Rounding<S::SerializeTupleVariant>;
    type SerializeMap = Rounding<S::SerializeMap>;
    type SerializeStruct = Rounding<S::SerializeStruct>;
    type SerializeStructVariant = Rounding<S::SerializeStructVariant>;

    forward_values!(
        serialize_bool: bool,
        serialize_i8: i8,
        serialize_i16: i16,
        serialize_i32: i32,
        serialize_i64: i64,
        serialize_i128: i128,
        serialize_u8: u8,
        serialize_u16: u16,
        serialize_u32: u32,
        serialize_u64: u64,
        serialize_u128: u128,
        serialize_char: char,
        serialize_str: &str,
        serialize_bytes: &[u8]
    );

    fn serialize_f64(self, v: f64) -> Result<S::Ok, S::Error> {
        self.0.serialize_f64(carried(v))
    }
    fn serialize_f32(self, v: f32) -> Result<S::Ok, S::Error> {
        self.0.serialize_f32(carried(v.into()) as f32)
    }
    fn serialize_none(self) -> Result<S::Ok, S::Error> {
        self.0.serialize_none()
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<S::Ok, S::Error> {
        self.0.serialize_some(&Carried(v))
    }
    fn serialize_unit(self) -> Result<S::Ok, S::Error> {
        self.0.serialize_unit()
    }
    fn serialize_unit_struct(self, name: &'static str) -> Result<S::Ok, S::Error> {
        self.0.serialize_unit_struct(name)
    }
    fn serialize_unit_variant(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
    ) -> Result<S::Ok, S::Error> {
        self.0.serialize_unit_variant(name, index, variant)
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        name: &'static str,
        v: &T,
    ) -> Result<S::Ok, S::Error> {
        self.0.serialize_newtype_struct(name, &Carried(v))
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        v: &T,
    ) -> Result<S::Ok, S::Error> {
        self.0.serialize_newtype_variant(name, index, variant, &Carried(v))
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<Self::SerializeSeq, S::Error> {
        self.0.serialize_seq(len).map(Rounding)
    }
    fn serialize_tuple(self, len: usize) -> Result<Self::SerializeTuple, S::Error> {
        self.0.serialize_tuple(len).map(Rounding)
    }
    fn serialize_tuple_struct(
        self,
        name: &'static str,
        len: usize,
    ) -> Result<Self::SerializeTupleStruct, S::Error> {
        self.0.serialize_tuple_struct(name, len).map(Rounding)
    }
    fn serialize_tuple_variant(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<Self::SerializeTupleVariant, S::Error> {
        self.0.serialize_tuple_variant(name, index, variant, len).map(Rounding)
    }
    fn serialize_map(self, len: Option<usize>) -> Result<Self::SerializeMap, S::Error> {
        self.0.serialize_map(len).map(Rounding)
    }
    fn serialize_struct(
        self,
        name: &'static str,
        len: usize,
    ) -> Result<Self::SerializeStruct, S::Error> {
        self.0.serialize_struct(name, len).map(Rounding)
    }
    fn serialize_struct_variant(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<Self::SerializeStructVariant, S::Error> {
        self.0.serialize_struct_variant(name, index, variant, len).map(Rounding)
    }
    fn is_human_readable(&self) -> bool {
        self.0.is_human_readable()
    }
}

/// The parts of sequences, tuples and their kinds, each handed on rounded.
macro_rules! forward_parts {
    ($($kind:ident :: $part:ident),*) => {$(
        impl<S: ser::$kind> ser::$kind for Rounding<S> {
            type Ok = S::Ok;
            type Error = S::Error;
            fn $part<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), S::Error> {
                self.0.$part(&Carried(v))
            }
            fn end(self) -> Result<S::Ok, S::Error> {
                self.0.end()
            }
        }
    )*};
}

forward_parts!(
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
    SerializeTupleVariant::serialize_field
);

/// The named fields of structs and struct variants, each handed on rounded.
macro_rules! forward_fields {
    ($($kind:ident),*) => {$(
        impl<S: ser::$kind> ser::$kind for Rounding<S> {
            type Ok = S::Ok;
            type Error = S::Error;
            fn serialize_field<T: Serialize + ?Sized>(
                &mut self,
                key: &'static str,
                v: &T,
            ) -> Result<(), S::Error> {
                self.0.serialize_field(key, &Carried(v))
            }
            fn skip_field(&mut self, key: &'static str) -> Result<(), S::Error> {
                self.0.skip_field(key)
            }
            fn end(self) -> Result<S::Ok, S::Error> {
                self.0.end()
            }
        }
    )*};
}

forward_fields!(SerializeStruct, SerializeStructVariant);

impl<S: ser::SerializeMap> ser::SerializeMap for Rounding<S> {
    type Ok = S::Ok;
    type Error = S::Error;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, k: &T) -> Result<(), S::Error> {
        self.0.serialize_key(&Carried(k))
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), S::Error> {
        self.0.serialize_value(&Carried(v))
    }
    fn end(self) -> Result<S::Ok, S::Error> {
        self.0.end()
    }
}

#[cfg(test)]
mod tests {
    use super::{Carried, carried, text};

    #[test]
    fn floats_keep_seven_significant_digits_and_their_shortest_form() {
        assert_eq!(text(0.1 + 0.2), "0.3");
        assert_eq!(text(2.0 / 3.0), "0.6666667");
        assert_eq!(text(-1234.56789), "-1234.568");
        assert_eq!(text(1.0 / 3.0 * 1e-12), "3.333333e-13");
        assert_eq!(text(25.000000000000004), "25.0");
        assert_eq!(text(0.0), "0.0");
        assert!(carried(f64::NAN).is_nan() && carried(f64::INFINITY) == f64::INFINITY);
        assert_eq!(text(f64::MIN_POSITIVE), "2.225074e-308");
        assert_eq!(text(-f64::MAX), "-1.797693e308");
    }

    #[test]
    fn a_rows_floats_are_rounded_at_any_depth_and_nothing_else_changes() {
        #[derive(serde::Serialize)]
        struct Row {
            name: &'static str,
            count: u64,
            x: f64,
            maybe: Option<f64>,
        }
        let row = Row { name: "a", count: 7, x: 0.1 + 0.2, maybe: Some(1.0 / 3.0) };
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(Carried(&row)).unwrap();
        let csv = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(csv, "name,count,x,maybe\na,7,0.3,0.3333333\n");
        let nested = (row, [1e-20 / 3.0, 2.0]);
        let json = serde_json::to_string(&Carried(&nested)).unwrap();
        let expected = r#"[{"name":"a","count":7,"x":0.3,"maybe":0.3333333},[3.333333e-21,2.0]]"#;
        assert_eq!(json, expected);
    }
}
