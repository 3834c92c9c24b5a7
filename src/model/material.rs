//! MOCK
pub struct MaterialTable;
impl MaterialTable {
    pub fn builtin() -> Self {
        MaterialTable
    }
    pub fn mu(&self, _a: &str, _b: &str) -> Option<f64> {
        Some(0.5)
    }
}
