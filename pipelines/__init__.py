"""Entry points: short scripts that read a config and call the library."""
