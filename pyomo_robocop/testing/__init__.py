"""Test problems and helpers shipped with the package (importable by users and by the test suite)."""
