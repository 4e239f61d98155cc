//! Output: VTK XML for ParaView (`.vtu` per frame, `.pvd` series) and CSV time series.

pub mod csv;
pub mod vtk;
