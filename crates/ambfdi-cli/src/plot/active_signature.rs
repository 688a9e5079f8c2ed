//! The active signature table as a grid: for each candidate fault at its test magnitude (rows),
//! what noise-free active diagnosis of it concludes (columns: a kind at an axis), found or not
//! told apart from the fault found, one panel per measurement view. Drawn beside the passive
//! heat map.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::backend::{Draw, render_sized};
use super::style::{AXIS, CAPTION, HPos, Mark, Pos, SMALL, TICK, VPos, key, text, text_at};
use super::{Figure, PlotError};
use ambfdi::diagnosis::active::ActiveSignatureTable;

/// Axis label: rows.
pub const TEST_FAULT_LABEL: &str = "Candidate fault (test magnitude)";
/// Axis label: columns.
pub const CONCLUSION_LABEL: &str = "What active diagnosis concludes (kind at axis)";

/// Colour of a conclusion found.
const FOUND: RGBColor = RGBColor(44, 130, 60);
/// Colour of a conclusion not told apart from the one found.
const TIED: RGBColor = RGBColor(250, 190, 90);
/// Colour of an empty cell.
const EMPTY: RGBColor = RGBColor(246, 246, 246);

#[derive(Clone, Copy, PartialEq)]
enum Cell {
    Empty,
    Found,
    Tied,
}

struct ActiveDraw {
    views: Vec<String>,
    rows: Vec<String>,
    columns: Vec<String>,
    /// cells[view][row][column]
    cells: Vec<Vec<Vec<Cell>>>,
}

/// The active signature tables of a detector (`active_signatures.svg`, `.png`).
///
/// # Errors
/// [`PlotError::Data`] for no table or no entry.
pub fn active_signature_figure(tables: &[ActiveSignatureTable]) -> Result<Figure, PlotError> {
    let tables: Vec<&ActiveSignatureTable> = tables.iter().take(2).collect();
    let Some(first) = tables.first() else {
        return Err(PlotError::Data("active signatures: no table".into()));
    };
    if first.entries.is_empty() {
        return Err(PlotError::Data("active signatures: no candidate".into()));
    }
    let rows: Vec<String> = first
        .entries
        .iter()
        .map(|e| e.test_fault.to_grammar())
        .collect();
    let mut columns: Vec<String> = Vec::new();
    for e in tables.iter().flat_map(|t| t.entries.iter()) {
        let key = format!("{} {}", e.kind.words(), e.axis);
        if !columns.contains(&key) {
            columns.push(key);
        }
    }
    let cells = tables
        .iter()
        .map(|t| {
            rows.iter()
                .map(|r| {
                    let e = t.entries.iter().find(|e| &e.test_fault.to_grammar() == r);
                    columns
                        .iter()
                        .map(|c| match e {
                            Some(e) if e.found.iter().any(|f| &key_of(f) == c) => Cell::Found,
                            Some(e) if e.indistinguishable_from.iter().any(|f| &key_of(f) == c) => {
                                Cell::Tied
                            }
                            _ => Cell::Empty,
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    // Rows of at most 48 px: a short figure for a few candidates.
    let height = (260 + 48 * rows.len() as u32 + 110).clamp(500, super::FIGURE_HEIGHT);
    render_sized(
        "active_signatures",
        "Active signatures: what the test signals conclude for each candidate fault",
        &[TEST_FAULT_LABEL, CONCLUSION_LABEL],
        (super::FIGURE_WIDTH, height),
        &ActiveDraw {
            views: tables
                .iter()
                .map(|t| format!("{} view", t.view.name()))
                .collect(),
            rows,
            columns,
            cells,
        },
    )
}

fn key_of(f: &ambfdi::diagnosis::DiagnosedFault) -> String {
    format!("{} {}", f.kind.words(), f.location)
}

impl Draw for ActiveDraw {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let area = key(
            area,
            &[
                (Mark::Swatch(FOUND, FOUND), "found".to_string()),
                (Mark::Swatch(TIED, TIED), "not told apart from it".into()),
                (
                    Mark::Swatch(EMPTY, RGBColor(200, 200, 200)),
                    "not concluded".into(),
                ),
            ],
        )?;
        let (w, h) = area.dim_in_pixel();
        let (w, h) = (w as i32, h as i32);
        let row_style = text_at(TICK - 2.0, HPos::Right, VPos::Center);
        let mut label_w = 60;
        for r in &self.rows {
            label_w = label_w.max(area.estimate_text_size(r, &row_style)?.0 as i32 + 12);
        }
        let left = 40 + label_w;
        let gap = 36;
        let nv = self.views.len() as i32;
        let nc = self.columns.len().max(1) as i32;
        let top = 200;
        let bottom = h - 52;
        let cw = ((w - left - 10 - gap * (nv - 1)) / nv / nc).max(8);
        let rh = ((bottom - top) / self.rows.len().max(1) as i32).clamp(8, 48);
        let bottom = top + rh * self.rows.len() as i32;
        area.draw(&Text::new(
            TEST_FAULT_LABEL,
            (14, (top + bottom) / 2),
            text(AXIS)
                .transform(FontTransform::Rotate270)
                .pos(Pos::new(HPos::Center, VPos::Top)),
        ))?;
        for (i, r) in self.rows.iter().enumerate() {
            area.draw(&Text::new(
                r.clone(),
                (left - 8, top + rh * i as i32 + rh / 2),
                row_style.clone(),
            ))?;
        }
        let (bx, by) = area.get_base_pixel();
        let mut x_end = left;
        for (v, view) in self.views.iter().enumerate() {
            let x0 = left + v as i32 * (cw * nc + gap);
            x_end = x0 + cw * nc;
            super::style::note_frame(bx + x0..bx + x_end, by + top..by + bottom);
            area.draw(&Text::new(
                view.clone(),
                ((x0 + x_end) / 2, 4),
                text_at(CAPTION, HPos::Center, VPos::Top),
            ))?;
            for (j, c) in self.columns.iter().enumerate() {
                // Column heads rotated, reading upwards, above the grid.
                area.draw(&Text::new(
                    c.clone(),
                    (x0 + cw * j as i32 + cw / 2, top - 8),
                    text(SMALL)
                        .transform(FontTransform::Rotate270)
                        .pos(Pos::new(HPos::Left, VPos::Center)),
                ))?;
            }
            for (i, row) in self.cells[v].iter().enumerate() {
                for (j, c) in row.iter().enumerate() {
                    let (cx, cy) = (x0 + cw * j as i32, top + rh * i as i32);
                    let fill = match c {
                        Cell::Found => FOUND,
                        Cell::Tied => TIED,
                        Cell::Empty => EMPTY,
                    };
                    area.draw(&Rectangle::new(
                        [(cx, cy), (cx + cw, cy + rh)],
                        fill.filled(),
                    ))?;
                    area.draw(&Rectangle::new(
                        [(cx, cy), (cx + cw, cy + rh)],
                        WHITE.stroke_width(1),
                    ))?;
                }
            }
        }
        area.draw(&Text::new(
            CONCLUSION_LABEL,
            ((left + x_end) / 2, bottom + 14),
            text_at(AXIS, HPos::Center, VPos::Top),
        ))?;
        Ok(())
    }
}
