//! The seed papers' models: Perreault, Heckman & Sandercock's two-element model (cat soleus)
//! and Blümel et al.'s four-element model (stick insect), with their presets.

pub mod four_element;
pub mod presets;
pub mod two_element;
