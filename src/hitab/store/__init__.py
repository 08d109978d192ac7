"""The SQLite project file: the library and every example, versioned, durable, never destroyed."""

from hitab.store.project import SCHEMA_VERSION, DefinitionVersion, Project, StatusChange

__all__ = ["SCHEMA_VERSION", "DefinitionVersion", "Project", "StatusChange"]
