"""Output: VTK XML time series for ParaView and the summary.json of a run."""

from pmm.io.summary import Summary
from pmm.io.vtk import PolyData, SeriesWriter

__all__ = ["PolyData", "SeriesWriter", "Summary"]
