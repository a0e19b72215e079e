include!("../fmu/cdylib_link_args.rs");
