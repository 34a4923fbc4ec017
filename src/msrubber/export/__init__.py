"""The device in the user's own tools: the material, its inverse model and the field actuator as a C99
library (:mod:`msrubber.export.c_library`)."""

from .c_library import CLibrary, compile_library, find_c_compiler, write_c_library

__all__ = ["CLibrary", "compile_library", "find_c_compiler", "write_c_library"]
