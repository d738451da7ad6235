"""The documentation of a config dataclass's fields, read from the comments beside them in its source.

A field is documented by the comment on its line, continued by comment-only lines indented deeper than the
field (`#` under `#`); a leading `[unit]` is its unit. A comment-only line at the fields' indentation starts a
section (`# laser model`). So each parameter's default and meaning stay on one line of the component's
config module, and `tools/render_node_docs` turns them into docs/nodes/*.md.
"""
import ast
import dataclasses
import inspect
import io
import re
import textwrap
import tokenize
from dataclasses import dataclass

from project4.config_values import field_default

UNIT = re.compile(r'^\[([^\]]+)\]\s*')


@dataclass(frozen=True)
class FieldDoc:
    """One config field: name, type and default (as Python writes them), unit ('' = none), meaning, section."""

    name: str
    type: str
    default: object
    default_source: str
    unit: str
    meaning: str
    section: str
    owner: str


def _class_comments(cls):
    """{field name: (annotation, default source, comment text, section)} from cls's own class body."""
    source = textwrap.dedent(inspect.getsource(cls))
    tree = ast.parse(source)
    body = next(node for node in tree.body if isinstance(node, ast.ClassDef))
    comments = {}                        # row -> (column of #, column of its text, text)
    code_rows = set()
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            text = tok.string[1:]
            text_col = tok.start[1] + 1 + len(text) - len(text.lstrip())
            comments[tok.start[0]] = (tok.start[1], text_col, text.strip())
        elif tok.type not in (tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT,
                              tokenize.ENDMARKER):
            code_rows.update(range(tok.start[0], tok.end[0] + 1))
    fields = [node for node in body.body if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)]
    indent = fields[0].col_offset if fields else 0
    # A section title sits at the fields' indentation ('# laser model'); a continuation line's text is
    # indented further ('#      ... more'), under the field's comment.
    section_rows = {row: text for row, (col, text_col, text) in comments.items()
                    if row not in code_rows and col == indent and text_col <= indent + 2}
    out = {}
    for node in fields:
        parts = []
        end = node.end_lineno
        if end in comments and end in code_rows:
            parts.append(comments[end][2])
        row = end + 1
        while row in comments and row not in code_rows and row not in section_rows:
            parts.append(comments[row][2])
            row += 1
        earlier = [r for r in section_rows if r < node.lineno]
        section = ''
        if earlier:                      # a title may run over several comment lines
            first = last = max(earlier)
            while first - 1 in section_rows:
                first -= 1
            section = ' '.join(section_rows[r] for r in range(first, last + 1))
        default = ast.get_source_segment(source, node.value) if node.value is not None else ''
        out[node.target.id] = (ast.get_source_segment(source, node.annotation), default, ' '.join(parts), section)
    return out


def field_docs(config_class):
    """[FieldDoc] of every field of the dataclass `config_class`, in field order (bases' fields first).

    A field with no comment gets meaning '' (test/ros/test_node_docs.py fails on that).
    """
    found = {}
    for cls in reversed(config_class.__mro__):
        if dataclasses.is_dataclass(cls) and cls is not object:
            for name, value in _class_comments(cls).items():
                found[name] = value + (cls.__name__,)
    docs = []
    for f in dataclasses.fields(config_class):
        annotation, default_source, text, section, owner = found.get(f.name, (str(f.type), '', '', '', ''))
        match = UNIT.match(text)
        unit = match.group(1) if match else ''
        meaning = text[match.end():] if match else text
        docs.append(FieldDoc(f.name, annotation, field_default(f), default_source, unit, meaning.strip(),
                             section, owner))
    return docs
