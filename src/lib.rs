//! cablespace facade
