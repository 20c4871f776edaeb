"""Where the ontology lives: an owlready2 World per knowledge base, in memory or in SQLite."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path
from typing import Any

import owlready2 as ow

from planhrc.errors import InvalidValueError
from planhrc.ontology.tbox import IRI, NAMESPACE, VERSION, VERSION_IRI


def open_world(path: str | Path | None = None) -> Any:
    """An isolated World; with a path, an SQLite quadstore that survives a killed process."""
    if path is None:
        return ow.World()
    p = Path(path)
    if p.exists() and p.is_dir():
        raise InvalidValueError(f"{p} is a directory; give the knowledge base's file name")
    if p.exists() and p.stat().st_size > 0:
        check_quadstore(p)
    p.parent.mkdir(parents=True, exist_ok=True)
    # WAL with synchronous=NORMAL: a commit survives the process dying (SIGKILL) and takes well
    # under a millisecond; only a power cut may lose the last commits.
    world = ow.World(filename=str(p), exclusive=False, journal_mode="WAL")
    world.graph.db.commit()
    world.graph.db.execute("PRAGMA synchronous=NORMAL")
    return world


SQLITE_MAGIC = b"SQLite format 3\x00"


def check_quadstore(path: Path) -> None:
    """Refuse, without changing it, a file that is not an owlready2 quadstore (read-only look)."""
    import sqlite3

    if not path.is_file():
        raise InvalidValueError(f"{path}: not a regular file; give a knowledge base file")
    with path.open("rb") as fh:
        magic = fh.read(len(SQLITE_MAGIC))
    if magic != SQLITE_MAGIC:
        raise InvalidValueError(f"{path}: not an SQLite file, so not a planhrc knowledge base")
    try:
        with contextlib.closing(
            sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
        ) as db:
            tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    except sqlite3.DatabaseError as exc:
        raise InvalidValueError(f"{path}: a damaged SQLite file ({exc})") from None
    if not {"store", "quads", "objs"} & tables or "resources" not in tables:
        raise InvalidValueError(
            f"{path}: an SQLite file of another program (tables {', '.join(sorted(tables)) or 'none'}); "
            "not a planhrc knowledge base"
        )


def commit(world: Any) -> None:
    """Make every change so far durable in the quadstore (no-op in memory)."""
    world.graph.commit()


def export_rdfxml(world: Any, abox_iri: str, target: str | Path) -> Path:
    """One RDF/XML file with the TBox and the ABox, for Protégé: the import is inlined."""
    import rdflib

    merged = rdflib.Graph()
    for onto in world.ontologies.values():
        buf = io.BytesIO()
        onto.save(buf, format="rdfxml")
        merged.parse(data=buf.getvalue(), format="xml")
    owl = rdflib.OWL
    abox = rdflib.URIRef(abox_iri)
    merged.remove((abox, owl.imports, None))
    for s in list(merged.subjects(rdflib.RDF.type, owl.Ontology)):
        if s != abox:
            merged.remove((s, None, None))
    merged.add((abox, owl.versionInfo, rdflib.Literal(f"planhrc TBox {VERSION}")))
    merged.add((abox, rdflib.RDFS.comment, rdflib.Literal(f"TBox {IRI} ({VERSION_IRI}) inlined")))
    merged.bind("tbox", NAMESPACE)
    merged.bind("abox", abox_iri + "#")
    out = Path(target)
    out.write_bytes(merged.serialize(format="xml").encode())
    return out
