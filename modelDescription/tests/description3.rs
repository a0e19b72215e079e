//! The FMI 3.0 modelDescription.xml written from the same table as the FMI 2.0 one:
//! element per type, Float64Type definitions, the independent variable, ModelStructure by
//! value reference, and an instantiationToken of its own.

use model_description::*;

mod common;
use common::{attr, elements, sample};

#[test]
fn print_it() {
    println!("{}", model_description_xml3(&sample()));
}
