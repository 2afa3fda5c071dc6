//! The whole window: toolbar on top, status bar, inspector on the left, timeline and strip(s) at
//! the bottom, the scene (two side by side when diffing) in the middle, and the collapse tree
//! under it at the collapse step. Each panel's reply is merged in drawing order.

use egui::Ui;

use crate::session::{Reply, Session};
use crate::steps::Phase;
use crate::views::memory::Side;
use crate::views::status::{self, FrameInfo};
use crate::views::{inspector, keys, scene, strip, timeline, toolbar, tree};

pub fn show(ui: &mut Ui, d: &Session, frame: &FrameInfo) -> Reply {
    let mut reply = keys::show(ui, d);
    egui::Panel::top("toolbar").show(ui, |ui| reply.merge(toolbar::show(ui, d)));
    egui::Panel::bottom("status").show(ui, |ui| status::status_bar(ui, d, frame));
    if d.a.is_none() {
        egui::CentralPanel::default().show(ui, |ui| status::error_page(ui, d));
        return reply;
    }
    egui::Panel::left("inspector").default_size(340.0).show(ui, |ui| {
        egui::ScrollArea::vertical().show(ui, |ui| reply.merge(inspector::show(ui, d)));
    });
    egui::Panel::bottom("timeline").resizable(true).default_size(150.0).show(ui, |ui| reply.merge(timeline::show(ui, d)));
    egui::Panel::bottom("strip").resizable(true).default_size(if d.b.is_some() { 250.0 } else { 150.0 }).show(ui, |ui| {
        reply.merge(strips(ui, d));
    });
    egui::CentralPanel::default().show(ui, |ui| reply.merge(central(ui, d)));
    reply
}

fn strips(ui: &mut Ui, d: &Session) -> Reply {
    let mut reply = Reply::default();
    let two = d.b.is_some();
    let h = if two { (ui.available_height() - 8.0) / 2.0 } else { ui.available_height() };
    for side in [Side::A, Side::B] {
        if side.run(d).is_some() {
            ui.allocate_ui(egui::vec2(ui.available_width(), h), |ui| reply.merge(strip::show(ui, d, side)));
        }
    }
    reply
}

fn central(ui: &mut Ui, d: &Session) -> Reply {
    let Some(step) = d.current() else { return Reply::default() };
    let mut reply = Reply::default();
    let collapse = step.phase == Phase::Collapse;
    let scene_height = if collapse { ui.available_height() * 0.55 } else { ui.available_height() };
    let width = ui.available_width();
    ui.allocate_ui(egui::vec2(width, scene_height), |ui| {
        if d.b.is_some() {
            ui.columns(2, |cols| {
                reply.merge(scene::show(&mut cols[0], d, Side::A));
                reply.merge(scene::show(&mut cols[1], d, Side::B));
            });
        } else {
            reply.merge(scene::show(ui, d, Side::A));
        }
    });
    if collapse {
        reply.merge(tree::show(ui, d));
    }
    reply
}
