pub mod fe;
pub mod io;
