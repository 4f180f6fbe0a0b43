"""Mitsuba 3 references: components, blame AOVs, variance, content-addressed cache."""
