"""Declarative scene specs shipped as package data (one YAML file per setting)."""
