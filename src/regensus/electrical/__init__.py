"""The study-A electrical chain: PMSM, rectifier, buck-boost converter, store (SPEC §3)."""
