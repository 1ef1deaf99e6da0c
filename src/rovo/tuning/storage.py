"""Optuna storage URLs, checked before a study starts: a clear error instead of a failure in the database layer."""

from __future__ import annotations

from pathlib import Path

__all__ = ["check_storage"]


def check_storage(url: str | None) -> Path | None:
    """Check a storage URL for :func:`rovo.tuning.tune`; return the SQLite file it names, if any.

    Parameters
    ----------
    url : str or None
        An SQLAlchemy database URL (``sqlite:///study.db``,
        ``postgresql://user@host/db``, ...); ``None`` for a study in memory.

    Returns
    -------
    Path or None
        The database file of an SQLite URL (``None`` for other databases,
        an in-memory SQLite database, an SQLite URI or no storage).

    Raises
    ------
    ValueError
        If ``url`` is not a database URL (e.g. a bare file name), names a
        database SQLAlchemy has no dialect for, or is an SQLite file whose
        folder does not exist or that is a folder.
    """
    if url is None:
        return None
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError, NoSuchModuleError

    example = "such as sqlite:///study.db"
    try:
        parsed = make_url(url)
    except ArgumentError:
        raise ValueError(f"storage must be a database URL {example}, got {url!r}") from None
    try:
        dialect = parsed.get_dialect()
    except NoSuchModuleError:
        raise ValueError(f"storage: {parsed.drivername!r} is not a database SQLAlchemy knows (a URL {example}), "
                         f"got {url!r}") from None
    try:
        dialect.import_dbapi()
    except ImportError as exc:
        raise ValueError(f"storage: the {parsed.get_backend_name()} driver {dialect.driver!r} is not installed "
                         f"({exc}): install it (pip install {dialect.driver}) or name an installed driver in the URL "
                         f"({parsed.get_backend_name()}+DRIVER://...)") from None
    if parsed.get_backend_name() != "sqlite":
        _check_connection(url)
        return None
    if not parsed.database or parsed.database == ":memory:" or parsed.query.get("uri"):
        return None
    path = Path(parsed.database)
    if not path.parent.is_dir():
        raise ValueError(f"storage: the folder {str(path.parent)!r} of the SQLite database does not exist, got {url!r}")
    if path.is_dir():
        raise ValueError(f"storage: {str(path)!r} is a folder, not an SQLite database file, got {url!r}")
    return path


def _check_connection(url: str) -> None:
    """Connect to a database server once, so that an unreachable one is an error before the study starts."""
    from sqlalchemy import create_engine
    from sqlalchemy.exc import SQLAlchemyError

    engine = create_engine(url)
    try:
        with engine.connect():
            pass
    except SQLAlchemyError as exc:
        reason = " ".join(str(getattr(exc, "orig", exc)).split())
        raise ValueError(f"storage: cannot connect to the database of {url!r} ({reason})") from None
    finally:
        engine.dispose()
