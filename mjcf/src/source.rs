//! Where a loaded model's elements were written: file, line and column of every body, joint,
//! geom, site, actuator and height field, so that [`crate::validate()`] can point at the line of
//! each problem it finds in a model that came from a file (or from text such as an LLM's
//! answer), as the loader does for its own errors.
//!
//! The locations describe where the model came from, not what it is: they are not serialised,
//! the writer ignores them, and two models that differ only in their locations are equal. A
//! location is used only while the element at its index still has the name it was loaded with
//! and the model has as many elements of that kind as it was loaded with, so an edited model
//! (before [`crate::Model::recompile`]) never points at the wrong line.

use crate::model::Model;
use crate::tree::ElementRef;
use crate::xml::{Pos, SourceMap};

/// One element's place in its source.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Place {
    /// Index into [`SourceLocations::files`].
    file: u32,
    /// 1-based line.
    line: u32,
    /// 1-based column (characters).
    column: u32,
    /// The element's name when it was loaded.
    name: String,
}

/// The element kinds that have locations, in the order of the per-kind arrays.
#[derive(Debug, Clone, Copy)]
enum Kind {
    Body,
    Joint,
    Geom,
    Site,
    Actuator,
    HField,
}

impl Kind {
    const ALL: [Kind; 6] = [
        Kind::Body,
        Kind::Joint,
        Kind::Geom,
        Kind::Site,
        Kind::Actuator,
        Kind::HField,
    ];

    /// The kind and index of an element.
    fn of(e: ElementRef) -> (Kind, usize) {
        match e {
            ElementRef::Body(i) => (Kind::Body, i),
            ElementRef::Joint(i) => (Kind::Joint, i),
            ElementRef::Geom(i) => (Kind::Geom, i),
            ElementRef::Site(i) => (Kind::Site, i),
            ElementRef::Actuator(i) => (Kind::Actuator, i),
            ElementRef::HField(i) => (Kind::HField, i),
        }
    }

    /// The names of `model`'s elements of this kind, in model order.
    fn names(self, model: &Model) -> Vec<&str> {
        fn names<T>(xs: &[T], name: impl Fn(&T) -> &str) -> Vec<&str> {
            xs.iter().map(name).collect()
        }
        match self {
            Kind::Body => names(&model.bodies, |x| &x.name),
            Kind::Joint => names(&model.joints, |x| &x.name),
            Kind::Geom => names(&model.geoms, |x| &x.name),
            Kind::Site => names(&model.sites, |x| &x.name),
            Kind::Actuator => names(&model.actuators, |x| &x.name),
            Kind::HField => names(&model.hfields, |x| &x.name),
        }
    }
}

/// Source positions of a model's elements (empty for a model built in code).
#[derive(Debug, Clone, Default)]
pub struct SourceLocations {
    /// File labels, the main file first.
    files: Vec<String>,
    /// Per [`Kind`], in model order.
    places: [Vec<Place>; 6],
}

/// Locations are not part of a model's identity (see the module documentation).
impl PartialEq for SourceLocations {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// A source location: file label, 1-based line and column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location<'a> {
    /// The file label (the path given to the loader, or the label given to
    /// [`crate::parse_str`]).
    pub file: &'a str,
    /// 1-based line.
    pub line: usize,
    /// 1-based column in characters.
    pub column: usize,
}

impl SourceLocations {
    /// Where element `e` of `model` was written, if known and still valid for `model`.
    pub fn get(&self, model: &Model, e: ElementRef) -> Option<Location<'_>> {
        let (kind, index) = Kind::of(e);
        let places = &self.places[kind as usize];
        let names = kind.names(model);
        let place = places.get(index).filter(|_| places.len() == names.len())?;
        if place.name != names[index] {
            return None;
        }
        Some(Location {
            file: self.files.get(place.file as usize)?,
            line: place.line as usize,
            column: place.column as usize,
        })
    }

    /// Whether no element has a location (a model built in code).
    pub fn is_empty(&self) -> bool {
        self.places.iter().all(Vec::is_empty)
    }

    /// The locations of a freshly compiled model: `positions[kind]` holds the start-tag position
    /// of each element of that [`Kind`] in model order.
    pub(crate) fn from_loader(model: &Model, sources: &SourceMap, positions: &Positions) -> Self {
        let mut places: [Vec<Place>; 6] = Default::default();
        for kind in Kind::ALL {
            places[kind as usize] = positions[kind as usize]
                .iter()
                .zip(kind.names(model))
                .map(|(&p, name)| {
                    let (line, column) = sources.line_column(p);
                    Place {
                        file: p.file,
                        line: u32::try_from(line).unwrap_or(u32::MAX),
                        column: u32::try_from(column).unwrap_or(u32::MAX),
                        name: name.to_string(),
                    }
                })
                .collect();
        }
        SourceLocations {
            files: sources.files.iter().map(|f| f.label.clone()).collect(),
            places,
        }
    }
}

/// Start-tag positions of a model's elements, per [`Kind`] (`positions[kind as usize]`), in
/// model order (collected by the loader).
pub(crate) type Positions = [Vec<Pos>; 6];
