//! One palette for every view, so a colour means the same thing everywhere.

use egui::{Color32, RichText, Ui};

pub const CLUSTER: Color32 = Color32::from_rgb(70, 120, 190);
pub const ARROW: Color32 = Color32::from_rgb(120, 120, 130);
pub const MUTUAL: Color32 = Color32::from_rgb(235, 140, 20);
pub const NEW_NODE: Color32 = Color32::from_rgb(40, 160, 80);
pub const SELECTED: Color32 = Color32::from_rgb(220, 30, 120);
pub const WINDOW: Color32 = Color32::from_rgb(0, 160, 170);
pub const CHOSEN: Color32 = Color32::from_rgb(210, 40, 40);
pub const EMPTIED: Color32 = Color32::from_rgb(150, 150, 150);
pub const LEAF: Color32 = Color32::from_rgb(40, 160, 80);
pub const INTERIOR: Color32 = Color32::from_rgb(70, 120, 190);
pub const INVALID: Color32 = Color32::from_rgb(200, 200, 200);

/// The heading colour of the current step.
pub fn accent(ui: &Ui) -> Color32 {
    if ui.visuals().dark_mode { Color32::from_rgb(120, 190, 255) } else { Color32::from_rgb(20, 80, 160) }
}

/// The backdrop: the primitives, faint.
pub fn backdrop(ui: &Ui) -> Color32 {
    if ui.visuals().dark_mode { Color32::from_gray(70) } else { Color32::from_gray(205) }
}

pub fn with_alpha(c: Color32, a: u8) -> Color32 {
    Color32::from_rgba_unmultiplied(c.r(), c.g(), c.b(), a)
}

pub fn legend(ui: &mut Ui) {
    ui.horizontal_wrapped(|ui| {
        for (c, what) in [
            (CLUSTER, "cluster"),
            (ARROW, "nearest neighbour"),
            (MUTUAL, "mutual pair"),
            (NEW_NODE, "new node / BVH leaf"),
            (SELECTED, "selected"),
            (WINDOW, "search window"),
            (CHOSEN, "chosen neighbour"),
        ] {
            ui.label(RichText::new("■").color(c));
            ui.label(RichText::new(what).small());
        }
    });
}
