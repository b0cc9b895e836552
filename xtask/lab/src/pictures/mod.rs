//! Plots and pictures: the figures of a run (`figures`), line plots (`plot`, with text laid out by `glyphs`), the model
//! in four views (`view`) and a run as an animation (`animate`).

pub mod animate;
pub mod figures;
pub mod glyphs;
pub mod plot;
pub mod view;
