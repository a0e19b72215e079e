//! The plant's chambers: the gas parameters they and the orifices share; the equations
//! (eqs 1-7) are [`pneumatics::chamber`]'s.

pub use pneumatics::chamber::{gas_mass, pressure_rates, volume_rates, volumes};

use model_description::variables;
use serde::{Deserialize, Serialize};

variables! {
    /// The air in the chambers and through the orifices (the `gas.*` rows of
    /// [`PlantParams`](super::PlantParams), its field `gas`).
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct GasParams as parameters with names GasParamNames {
        /// Polytropic exponent, section 3.5.1 / Table 4.2 (1.27).
        pub polytropic: f64 = 1.27 => "gas.n" .quantity(Ratio).range(1.0, 1.67),
            "Polytropic exponent n of the chamber processes, in [1, 1.67] (section 3.5.1, Table 4.2: 1.27)";
        /// Gas temperature (constant, section 3.3.1), K. Table 4.2 (293 K).
        pub temperature: f64 = 293.0 => "gas.T" .quantity(Temperature).range(1.0, 2000.0),
            "Gas temperature T_s, constant, > 0 (section 3.3.1, Table 4.2: 293 K)";
        /// Specific gas constant of air, J/(kg K). 287 (standard value, eqs 5, 10).
        pub gas_constant: f64 = 287.0 => "gas.R" .quantity(GasConstant).range(1.0, 1e5),
            "Specific gas constant R of air, > 0 (287 J/(kg K))";
    }
}
