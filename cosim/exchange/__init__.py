"""Exchange with other tools: tables as FMUs, and scenarios as SSP 1.0 files (export, import, run).

Sits above the runner (an export plans the scenario); the master knows nothing of it.
"""

from cosim.exchange.table_fmu import build_table_fmu

__all__ = ["build_table_fmu"]
