"""Scenarios: the schema and strict loading, the generator families, the built-in files."""
