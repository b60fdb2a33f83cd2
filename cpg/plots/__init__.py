"""Figures of each pipeline stage (matplotlib, Agg backend); kept apart from the model code."""
