"""Foundations every layer uses: errors, range checks, complex and dual arithmetic, files."""
