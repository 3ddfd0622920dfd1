"""Analyses that know no element: static, modal."""
