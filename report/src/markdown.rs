//! Markdown helpers: pipe tables with a header row, and `mean ± std` cells.

/// A pipe table built row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column names.
    pub fn new(header: &[&str]) -> Self {
        Table {
            header: header.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Adds a row (missing cells are empty, extra cells are dropped).
    pub fn row(&mut self, mut cells: Vec<String>) {
        cells.resize(self.header.len(), String::new());
        self.rows.push(cells);
    }

    /// Whether no row was added.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The table as Markdown (ends with a newline). `|` inside cells is escaped.
    pub fn render(&self) -> String {
        let line = |cells: &[String]| {
            let cells: Vec<String> = cells.iter().map(|c| c.replace('|', "\\|")).collect();
            format!("| {} |\n", cells.join(" | "))
        };
        let mut s = line(&self.header);
        s.push_str(&format!(
            "|{}\n",
            self.header.iter().map(|_| "---|").collect::<String>()
        ));
        for r in &self.rows {
            s.push_str(&line(r));
        }
        s
    }
}

/// `mean ± std` with `digits` decimals; `–` for non-finite values.
pub fn pm(mean: f64, std: f64, digits: usize) -> String {
    if !mean.is_finite() {
        return "–".into();
    }
    if !std.is_finite() {
        return format!("{mean:.digits$}");
    }
    format!("{mean:.digits$} ± {std:.digits$}")
}

/// A signed percentage change from `base` to `value` (`–` when `base` is 0 or not finite).
pub fn percent_change(value: f64, base: f64) -> String {
    if !(value.is_finite() && base.is_finite()) || base == 0.0 {
        return "–".into();
    }
    format!("{:+.1} %", 100.0 * (value - base) / base.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_renders_and_escapes() {
        let mut t = Table::new(&["a", "b"]);
        t.row(vec!["1".into(), "x|y".into()]);
        t.row(vec!["2".into()]);
        assert_eq!(
            t.render(),
            "| a | b |\n|---|---|\n| 1 | x\\|y |\n| 2 |  |\n"
        );
    }

    #[test]
    fn numbers_format() {
        assert_eq!(pm(1.23456, 0.5, 2), "1.23 ± 0.50");
        assert_eq!(pm(f64::NAN, 0.5, 2), "–");
        assert_eq!(percent_change(150.0, 100.0), "+50.0 %");
        assert_eq!(percent_change(50.0, -100.0), "+150.0 %");
        assert_eq!(percent_change(1.0, 0.0), "–");
    }
}
