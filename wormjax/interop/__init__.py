"""Moving designs between wormjax and other libraries."""

from wormjax.interop.ncps import NcpsExport, from_ncps_wiring, to_ncps_wiring

__all__ = ["NcpsExport", "from_ncps_wiring", "to_ncps_wiring"]
