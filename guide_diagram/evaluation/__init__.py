"""Metrics (``metrics``) and figures (``plots``) computed from a run's logs and summary;
nothing here builds or runs a diagram.
"""
