//! The state colours every picture shares: the frames draw them, the movie's palette reserves
//! them exactly.

/// State colours (sRGB): chosen to differ in lightness as well as hue, so they read in grey too.
pub const INTACT_COLOR: [u8; 3] = [222, 212, 190];
pub const ONCE: [u8; 3] = [245, 150, 40];
pub const TWICE: [u8; 3] = [180, 20, 30];
pub const SEED: [u8; 3] = [40, 90, 215];
