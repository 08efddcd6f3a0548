"""Parse ``.sign`` text into :mod:`semiotics.grammar.syntax` trees.

The grammar (``sign.lark``) ships as package data and is compiled once per
process. Lark's errors are turned into :class:`~semiotics.errors.SignSyntaxError`
with the place, the source line, a caret and what was expected, in words.
"""

from __future__ import annotations

import functools
import gc
import math
import re
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, cast

from lark import Lark, Token, Transformer, UnexpectedCharacters, UnexpectedInput, UnexpectedToken
from lark.exceptions import VisitError

from semiotics.errors import SemioticsError, SignSyntaxError
from semiotics.grammar import syntax as ast
from semiotics.grammar.facts import FactRun, scan_facts
from semiotics.limits import INT64_MAX, INT64_MIN, current_limits, how_to_raise

__all__ = [
    "parse", "parse_lone_atom", "fact_clauses", "TERMINAL_WORDS", "PARSER_OPTIONS", "Separators", "grammar_text", "grammar_sha256",
]

#: How each terminal is named in messages.
TERMINAL_WORDS: dict[str, str] = {
    "SIGN": "'sign'",
    "QUERY": "'query'",
    "INCLUDE": "'include'",
    "NAME_KW": "'name'",
    "PERCEPT": "'percept'",
    "MEANING": "'meaning'",
    "ACTION": "'action'",
    "CELL": "'cell'",
    "POSITION": "'position'",
    "NOT": "'not'",
    "WORLD": "'world'",
    "LEARNER": "'learner'",
    "EXPERIMENT": "'experiment'",
    "IMPLIES": "':-'",
    "COLON": "':'",
    "LBRACE": "'{'",
    "RBRACE": "'}'",
    "LPAR": "'('",
    "RPAR": "')'",
    "COMMA": "','",
    "DOT": "'.'",
    "SEMI": "';'",
    "MINUS": "'-'",
    "PLUS": "'+'",
    "STAR": "'*'",
    "SLASH": "'/'",
    "PERCENT": "'%'",
    "ANON": "'_'",
    "CMP": "a comparison (= != < <= > >=)",
    "VAR": "a variable (?name)",
    "NAME": "a name",
    "STRING": "a string",
    "FLOAT": "a number",
    "INT": "an integer",
    "NEWLINE": "a new line",
    "_SEP": "a new line or ';'",
    "$END": "end of file",
}

# Where the grammar expects a NAME, say what that name is for.
_NAME_ROLES = {
    frozenset({"NAME", "RBRACE"}): "'}' or a setting name",
}

# Sets of terminals that read better as one word.
_GROUPS: tuple[tuple[frozenset[str], str], ...] = (
    (frozenset({"NOT", "NAME", "STRING", "INT", "FLOAT", "VAR", "ANON", "MINUS", "LPAR"}),
     "a literal (atom, 'not' atom or comparison)"),
    (frozenset({"NAME", "STRING", "INT", "FLOAT", "VAR", "ANON", "MINUS", "LPAR"}),
     "an expression (term, '-' or '(')"),
    (frozenset({"PLUS", "MINUS", "STAR", "SLASH", "PERCENT"}), "an arithmetic operator (+ - * / %)"),
    (frozenset({"NAME", "STRING", "INT", "FLOAT", "VAR", "ANON"}), "a term (name, string, number, ?variable or _)"),
    (frozenset({"NAME", "STRING", "INT", "FLOAT", "VAR"}), "a term (name, string, number or ?variable)"),
    (frozenset({"NAME", "STRING", "INT", "FLOAT"}), "a value (name, string or number)"),
    (frozenset({"INT", "FLOAT"}), "a number"),
)


class Separators:
    """Post-lexer: newlines and ';' separate settings inside blocks only.

    Inside a world/learner/experiment block (and outside parentheses) a run of
    newlines or semicolons becomes one ``_SEP`` token, and one is inserted
    before the closing brace. Everywhere else newlines are dropped and ``;``
    is left for the parser to reject.
    """

    always_accept = ("NEWLINE", "SEMI", "RBRACE", "UNTERMINATED")

    def process(self, stream: Iterator[Token]) -> Iterator[Token]:
        in_block = False
        pending_kind = 0  # 1 after BLOCK_KIND, 2 after its NAME
        parens = 0
        depth, max_depth = 0, current_limits().max_nesting
        last_emitted: str | None = None
        for tok in stream:
            kind = tok.type
            if kind == "UNTERMINATED":
                source = _BUILDER.source
                raise SignSyntaxError(
                    "unterminated string",
                    ast.Position(source.file, (tok.line or 0) + _BUILDER.line_offset, tok.column or 0, source),
                    'close it with \'"\' on the same line',
                )
            # Values nest (calls in settings); a bound on the depth keeps every
            # later walk over them (printing, comparing) far from Python's recursion limit.
            if kind == "LPAR":
                depth += 1
                if depth > max_depth:
                    source = _BUILDER.source
                    raise SignSyntaxError(
                        f"parentheses nested more than {max_depth} deep",
                        ast.Position(source.file, (tok.line or 0) + _BUILDER.line_offset, tok.column or 0, source),
                        how_to_raise("max_nesting"),
                    )
            elif kind == "RPAR":
                depth = max(depth - 1, 0)
            if not in_block:
                if kind == "NEWLINE":
                    continue
                if kind in ("WORLD", "LEARNER", "EXPERIMENT"):
                    pending_kind = 1
                elif pending_kind == 1 and kind == "NAME":
                    pending_kind = 2
                elif pending_kind == 2 and kind == "LBRACE":
                    in_block, pending_kind, parens = True, 0, 0
                else:
                    pending_kind = 0
                last_emitted = kind
                yield tok
                continue
            if kind in ("NEWLINE", "SEMI"):
                if parens > 0:
                    if kind == "SEMI":
                        yield tok
                    continue
                if last_emitted not in ("LBRACE", "_SEP"):
                    last_emitted = "_SEP"
                    yield Token.new_borrow_pos("_SEP", tok.value, tok)
                continue
            if kind == "LPAR":
                parens += 1
            elif kind == "RPAR":
                parens = max(parens - 1, 0)
            elif kind == "RBRACE" and parens == 0:
                if last_emitted not in ("LBRACE", "_SEP"):
                    yield Token.new_borrow_pos("_SEP", "", tok)
                in_block = False
            last_emitted = kind
            yield tok


#: Characters a string may not hold as written: C0 controls but the tab, DEL and
#: the C1 controls, the bidirectional controls and line separators (they hide or
#: reorder text on a terminal), and the Unicode noncharacters (XML cannot hold
#: them, so no GraphML or GEXF export could). ``\\n`` and ``\\t`` are written as escapes.
_NONCHARACTERS = "".join(chr(plane * 0x10000 + 0xFFFE) + chr(plane * 0x10000 + 0xFFFF) for plane in range(17))
_FORBIDDEN = "\x00-\x08\x0a-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069\ufdd0-\ufdef" + _NONCHARACTERS
_FORBIDDEN_CHAR = re.compile(f"[{_FORBIDDEN}]")


def _check_characters(token: Token, source: ast.Source, body: str) -> None:
    """Refuse a string whose text holds a character of ``_FORBIDDEN``, at that character."""
    found = _FORBIDDEN_CHAR.search(body)
    if found is None:
        return
    char = found.group()
    pos = ast.Position(source.file, (token.line or 0) + _BUILDER.line_offset,
                       (token.column or 0) + found.start() + 1, source)
    raise SignSyntaxError(
        f"a string may not hold the control character U+{ord(char):04X} ({ascii(char)[1:-1]})",
        pos,
        "write \\n or \\t for a new line or a tab; other control characters cannot stand in a name",
        code="control-character",
    )


def _unescape(token: Token, source: ast.Source, *, include: bool = False) -> str:
    body = str(token)[1:-1]
    if not include:  # an include name has its own check (semiotics.model.loader.check_include_name)
        _check_characters(token, source, body)
    out: list[str] = []
    i = 0
    escapes = {"n": "\n", "t": "\t", '"': '"', "\\": "\\"}
    while i < len(body):
        ch = body[i]
        if ch == "\\":
            nxt = body[i + 1]
            if nxt not in escapes:
                pos = ast.Position(
                    source.file, (token.line or 0) + _BUILDER.line_offset, (token.column or 0) + i + 1, source
                )
                raise SignSyntaxError(
                    f"unknown escape '\\{nxt}' in a string",
                    pos,
                    "expected one of \\n \\t \\\" \\\\",
                )
            out.append(escapes[nxt])
            i += 2
        else:
            out.append(ch)
            i += 1
    return "".join(out)


@dataclass(frozen=True)
class _AggregateParts:
    """``function [target] : body``, before the comparison makes it an Aggregate."""

    function: str
    target: ast.Expr | None
    body: tuple[ast.Literal, ...]
    position: ast.Position


class _ToSyntax(Transformer[Token, Any]):
    """Map lark's tree onto :mod:`semiotics.grammar.syntax` dataclasses."""

    def __init__(self) -> None:
        super().__init__()
        # Set before each parse (under _LOCK): the parser and this transformer
        # are built once and shared.
        self.source = ast.Source("<string>", "")
        # Lines of the text before the part lark parses (read by _fact_prefix).
        self.line_offset = 0
        # Anonymous variables seen in the clause being built: each '_' is a
        # variable of its own, numbered from 1 in every clause and query.
        self.anonymous_seen = 0
        # How deeply operators nest in each expression node built so far (by
        # id: the nodes live in the tree being built until the parse ends).
        self.depths: dict[int, int] = {}

    def _nested(self, node: Any, token: Token, *operands: Any) -> Any:
        """Record ``node``'s depth; refuse it beyond ``max_expression_depth``
        (every later walk over an expression recurses on its depth)."""
        depth = 1 + max(self.depths.get(id(o), 0) for o in operands)
        bound = current_limits().max_expression_depth
        if depth > bound:
            raise SignSyntaxError(
                f"arithmetic nested more than {bound} operators deep (a chain a + b + c nests 2 deep)",
                self._pos(token),
                "split the expression into several assignments (?s = ?a + ?b, ?t = ?s + ?c), or "
                + how_to_raise("max_expression_depth"),
                code="expression-depth",
            )
        self.depths[id(node)] = depth
        return node

    def _pos(self, token: Token) -> ast.Position:
        return ast.Position(self.source.file, (token.line or 0) + self.line_offset, token.column or 0, self.source)

    # ---- terms ----------------------------------------------------------
    def var(self, children: list[Token]) -> ast.Var:
        tok = children[0]
        return ast.Var(str(tok)[1:], self._pos(tok))

    def integer(self, tok: Token) -> int:
        """An integer literal, refused unless it fits in 64 bits."""
        digits = str(tok).lstrip("+-").lstrip("0")
        value = int(tok) if len(digits) <= 19 else None  # int() of huge texts is slow, then refused
        if value is None or not INT64_MIN <= value <= INT64_MAX:
            shown = str(tok) if len(str(tok)) <= 30 else f"{str(tok)[:12]}...({len(digits)} digits)"
            raise SignSyntaxError(
                f"integer {shown} is out of range", self._pos(tok),
                f"integers must fit in 64 bits ({INT64_MIN} to {INT64_MAX})",
            )
        return value

    def number(self, tok: Token) -> float:
        """A float literal, refused when it is too large to be finite."""
        value = float(tok)
        if not math.isfinite(value):
            shown = str(tok) if len(str(tok)) <= 30 else str(tok)[:30] + "..."
            raise SignSyntaxError(
                f"number {shown} is out of range", self._pos(tok),
                f"numbers must be finite (at most {sys.float_info.max:.6g} in magnitude)",
            )
        return value
    def operand(self, children: list[Token]) -> ast.Const:
        return self.const(children)

    def anonymous(self, children: list[Token]) -> ast.Var:
        self.anonymous_seen += 1
        return ast.Var(f"{ast.ANONYMOUS_PREFIX}{self.anonymous_seen}", self._pos(children[0]))

    def const(self, children: list[Token]) -> ast.Const:
        tok = children[0]
        value: ast.Value
        if tok.type == "STRING":
            value = ast.Text(_unescape(tok, self.source))
        elif tok.type == "INT":
            value = self.integer(tok)
        elif tok.type == "FLOAT":
            value = self.number(tok)
        else:
            value = str(tok)
        return ast.Const(value, self._pos(tok))

    # ---- logic ------------------------------------------------------------
    def atom(self, children: list[Any]) -> ast.Atom:
        name = children[0]
        args = tuple(
            c for c in children[1:] if isinstance(c, (ast.Var, ast.Const))
        )
        return ast.Atom(str(name), args, self._pos(name))

    def negation(self, children: list[Any]) -> ast.Negation:
        return ast.Negation(children[1], self._pos(children[0]))

    def head(self, children: list[Any]) -> ast.Atom:
        # Arguments may be expressions here; clause() turns them into variables.
        name = children[0]
        args = tuple(c for c in children[1:] if isinstance(c, (ast.Var, ast.Const, ast.Arithmetic, ast.Minus)))
        return _make(ast.Atom, {"predicate": str(name), "args": args, "position": self._pos(name)})

    def comparison(self, children: list[Any]) -> ast.Comparison | ast.Aggregate:
        left, op, right = children
        if isinstance(right, _AggregateParts):
            if str(op) != "=" or not isinstance(left, ast.Var) or left.is_anonymous:
                raise SignSyntaxError(
                    f"an aggregate gives a value to a variable: write ?n = {right.function} ..., "
                    f"not {left} {op} {right.function} ...",
                    left.position or right.position,
                    "compare the variable with the value in another literal, e.g. ?n = count : p(?x), ?n > 2",
                    code="bad-aggregate",
                )
            return ast.Aggregate(left, right.function, right.target, right.body, left.position)
        return ast.Comparison(str(op), left, right, left.position)

    def aggregate(self, children: list[Any]) -> _AggregateParts:
        name = children[0]
        second = children[1]  # the target, or the ':' (an inlined optional leaves no placeholder)
        target = None if isinstance(second, Token) else cast("ast.Expr", second)
        where = self._pos(name)
        function = str(name)
        if function not in ast.AGGREGATES:
            raise SignSyntaxError(
                f"unknown aggregate '{function}'", where,
                "the aggregates are " + ", ".join(ast.AGGREGATES), code="bad-aggregate",
            )
        if (function == "count") != (target is None):
            raise SignSyntaxError(
                "'count' takes no value to aggregate (write ?n = count : BODY)" if function == "count"
                else f"'{function}' needs the value to aggregate (write ?n = {function} ?v : BODY)",
                where, code="bad-aggregate",
            )
        body = tuple(c for c in children[2:]
                     if isinstance(c, (ast.Atom, ast.Negation, ast.Comparison, ast.Aggregate)))
        nested = next((c for c in body if isinstance(c, ast.Aggregate)), None)
        if nested is not None:
            raise SignSyntaxError("an aggregate inside an aggregate", nested.position or where,
                                  "define the inner aggregate as a rule of its own", code="bad-aggregate")
        return _AggregateParts(function, target, body, where)

    def arithmetic_sum(self, children: list[Any]) -> ast.Arithmetic:
        left, op, right = children
        return cast(ast.Arithmetic, self._nested(ast.Arithmetic(str(op), left, right, left.position), op, left, right))

    arithmetic_product = arithmetic_sum

    def minus(self, children: list[Any]) -> ast.Expr:
        sign, operand = children
        if isinstance(operand, ast.Const) and isinstance(operand.value, (int, float)):
            # '- 3' is the number -3, as '-3' is: one tree for both spellings.
            return ast.Const(-operand.value, self._pos(sign))
        return cast(ast.Expr, self._nested(ast.Minus(operand, self._pos(sign)), sign, operand))

    def group(self, children: list[Any]) -> ast.Expr:
        return cast("ast.Expr", children[1])

    def clause(self, children: list[Any]) -> ast.Clause:
        self.anonymous_seen = 0
        head = children[0]
        body = tuple(
            c for c in children[1:] if isinstance(c, (ast.Atom, ast.Negation, ast.Comparison, ast.Aggregate))
        )
        if all(isinstance(a, (ast.Var, ast.Const)) for a in head.args):
            return ast.Clause(head, body, head.position)
        # p(?x + 1) :- B.  is  p(?#1) :- B, ?#1 = ?x + 1.  (printed as written)
        args: list[ast.Term] = []
        written: list[tuple[int, ast.Expr]] = []
        equalities: list[ast.Literal] = []
        for position, arg in enumerate(head.args):
            if isinstance(arg, (ast.Var, ast.Const)):
                args.append(arg)
                continue
            var = ast.Var(f"{ast.HEAD_PREFIX}{len(written) + 1}", arg.position)
            args.append(var)
            written.append((position, arg))
            equalities.append(ast.Comparison("=", var, arg, arg.position))
        lowered = ast.Atom(head.predicate, tuple(args), head.position)
        return ast.Clause(lowered, body + tuple(equalities), head.position, tuple(written))

    def query(self, children: list[Any]) -> ast.Query:
        self.anonymous_seen = 0
        return ast.Query(children[1], self._pos(children[0]))

    def include(self, children: list[Any]) -> ast.Include:
        return ast.Include(_unescape(children[1], self.source, include=True), self._pos(children[0]))

    # ---- signs --------------------------------------------------------------
    def name_field(self, children: list[Token]) -> tuple[str, Any, ast.Position]:
        return ("label", ast.Text(_unescape(children[1], self.source)), self._pos(children[0]))

    def percept_field(self, children: list[Any]) -> tuple[str, Any, ast.Position]:
        return ("percept", children[1], self._pos(children[0]))

    def cell_percept(self, children: list[Token]) -> ast.CellPercept:
        ints = [c for c in children if c.type == "INT"]
        return ast.CellPercept(self.integer(ints[0]), self.integer(ints[1]), self._pos(children[0]))

    def position_percept(self, children: list[Token]) -> ast.PositionPercept:
        return ast.PositionPercept(self._pos(children[0]))

    def sensor_list(self, children: list[Token]) -> ast.SensorList:
        names = [c for c in children if c.type == "NAME"]
        return ast.SensorList(
            tuple(str(n) for n in names),
            tuple(self._pos(n) for n in names),
            self._pos(names[0]),
        )

    def meaning_field(self, children: list[Any]) -> tuple[str, Any, ast.Position]:
        clauses = tuple(c for c in children if isinstance(c, ast.Clause))
        return ("meaning", clauses, self._pos(children[0]))

    def action_field(self, children: list[Token]) -> tuple[str, Any, ast.Position]:
        kind = str(children[1])
        ints = [c for c in children if c.type == "INT"]
        field = ast.ActionField(kind, self.integer(ints[0]), self.integer(ints[1]), self._pos(children[1]))
        return ("action", field, self._pos(children[0]))

    def sign_decl(self, children: list[Any]) -> ast.SignDecl:
        keyword, name = children[0], children[1]
        parent_tok = children[3] if len(children) > 3 else None
        labels: list[ast.Text] = []
        label_pos: list[ast.Position] = []
        percepts: list[ast.Percept] = []
        meanings: list[tuple[ast.Clause, ...]] = []
        actions: list[ast.ActionField] = []
        for child in children:
            if not isinstance(child, tuple):
                continue
            kind, value, pos = child
            if kind == "label":
                labels.append(value)
                label_pos.append(pos)
            elif kind == "percept":
                percepts.append(value)
            elif kind == "meaning":
                meanings.append(value)
            elif kind == "action":
                actions.append(value)
        parent = str(parent_tok) if isinstance(parent_tok, Token) and parent_tok.type == "NAME" else None
        return ast.SignDecl(
            str(name),
            parent,
            tuple(labels),
            tuple(percepts),
            tuple(meanings),
            tuple(actions),
            self._pos(keyword),
            tuple(label_pos),
        )

    # ---- blocks ---------------------------------------------------------------
    def call(self, children: list[Any]) -> ast.Call:
        name = children[0]
        args = tuple(
            c for c in children[1:] if isinstance(c, (ast.Const, ast.Call, ast.Word))
        )
        return ast.Call(str(name), args, self._pos(name))

    def word(self, children: list[Token]) -> ast.Word:
        first = children[0]
        prev = first
        for tok in children[1:]:
            if tok.line != prev.line or tok.column != (prev.column or 0) + len(prev):
                raise SignSyntaxError(
                    "spaces are not allowed inside a hyphenated word",
                    self._pos(tok),
                    f"write '{''.join(str(c) for c in children)}' without spaces",
                )
            prev = tok
        return ast.Word("".join(str(c) for c in children), self._pos(first))

    def setting(self, children: list[Any]) -> ast.Setting:
        key = children[0]
        values = tuple(children[1:])
        return ast.Setting(str(key), values, self._pos(key))

    def block(self, children: list[Any]) -> ast.Block:
        kind, name = children[0], children[1]
        settings = tuple(c for c in children if isinstance(c, ast.Setting))
        return ast.Block(str(kind), str(name), settings, self._pos(kind), self._pos(name))

    def start(self, children: list[Any]) -> tuple[Any, ...]:
        return tuple(children)

    def lone_atom(self, children: list[Any]) -> ast.Atom:
        return cast(ast.Atom, children[0])


def _expected_words(expected: set[str]) -> str:
    names = set(expected)
    if "WORLD" in names or "SIGN" in names:
        return "expected a statement (sign, fact, rule, query, world, learner, experiment or include)"
    role = _NAME_ROLES.get(frozenset(names - {"NEWLINE", "SEMI"}))
    if role:
        return f"expected {role}"
    names -= {"NEWLINE", "SEMI"}
    groups: list[str] = []
    for members, word in _GROUPS:
        if members <= names:
            names -= members
            groups.append(word)
    words = sorted(groups + [TERMINAL_WORDS.get(n, n.lower()) for n in names])
    if not words:
        return "expected nothing more here"
    if len(words) == 1:
        return f"expected {words[0]}"
    return "expected " + ", ".join(words[:-1]) + " or " + words[-1]


def _describe_token(tok: Token) -> str:
    if tok.type == "$END":
        return "end of file"
    if tok.type in ("NEWLINE", "_SEP") and tok.value in ("\n", "\r\n", ""):
        return "a new line"
    bare = {"NAME": "name", "INT": "integer", "FLOAT": "number", "VAR": "variable"}
    if tok.type in bare:
        return f"{bare[tok.type]} '{tok.value}'"
    if tok.type == "STRING":
        return f"string {tok.value}"
    return TERMINAL_WORDS.get(tok.type, tok.type)


_LOCK = threading.Lock()
_BUILDER = _ToSyntax()


def grammar_text() -> str:
    """The text of ``sign.lark``, as shipped with the package."""
    from importlib import resources

    return resources.files("semiotics.grammar").joinpath("sign.lark").read_text("utf-8")


def grammar_sha256() -> str:
    """The SHA-256 of ``sign.lark``, which the generated tables record to be found stale."""
    import hashlib

    return hashlib.sha256(grammar_text().encode("utf-8")).hexdigest()


#: The options the parser is built with (the tables in ``tables.py`` record them too).
PARSER_OPTIONS: dict[str, Any] = {"parser": "lalr", "lexer": "contextual", "propagate_positions": True,
                                  "maybe_placeholders": True, "start": ["start", "lone_atom"]}


@functools.lru_cache(maxsize=1)
def _parser() -> Lark:
    """The LALR parser, built once; it runs :class:`_ToSyntax` inline (no tree).

    Loaded from the generated tables (``tables.py``, plain data) when they were
    made from this grammar with this lark; otherwise built from the grammar.
    """
    import lark

    from semiotics.grammar import tables

    if tables.LARK_VERSION == lark.__version__ and tables.GRAMMAR_SHA256 == grammar_sha256():
        return Lark._load_from_dict(tables.DATA, tables.MEMO, transformer=_BUILDER, postlex=Separators())
    # The strict check (terminal collisions) runs in the tests, not at every start.
    return Lark(grammar_text(), postlex=Separators(), transformer=_BUILDER, **PARSER_OPTIONS)


def _parser_expects(err: UnexpectedToken) -> set[str]:
    """The terminals the parser state accepts (the lexer's view is wider)."""
    try:
        choices = err.interactive_parser.accepts()
    except Exception:  # pragma: no cover - older lark without choices()
        return set(err.expected)
    return {name for name in choices if name.lstrip("_").isupper() or name == "$END"}


def _state_expects(err: UnexpectedCharacters) -> set[str]:
    """Terminals the parser state accepts (keywords included, unlike ``allowed``)."""
    state = getattr(err, "state", None)
    try:
        table = state.parse_conf.parse_table.states[state.position]  # type: ignore[union-attr]
    except (AttributeError, KeyError, TypeError):
        return set(err.allowed or ()) - {"NEWLINE", "SEMI", "RBRACE"}
    return {name for name in table if name.lstrip("_").isupper() or name == "$END"}


def _syntax_error(err: UnexpectedInput, source: ast.Source, line_offset: int = 0) -> SignSyntaxError:
    line = (getattr(err, "line", 0) or 0) + line_offset
    column = getattr(err, "column", 0) or 0
    if isinstance(err, UnexpectedToken):
        tok = err.token
        if tok.type == "$END":
            lines = source.text.splitlines() or [""]
            line, column = len(lines), len(lines[-1]) + 1
        pos = ast.Position(source.file, line, column, source)
        return SignSyntaxError(
            f"unexpected {_describe_token(tok)}", pos, _expected_words(_parser_expects(err))
        )
    if isinstance(err, UnexpectedCharacters):
        pos = ast.Position(source.file, line, column, source)
        at = (err.pos_in_stream or 0) + _offset_of_line(source.text, line_offset)
        char = source.text[at] if at < len(source.text) else ""
        if char == '"':
            return SignSyntaxError("unterminated string", pos, 'close it with \'"\' on the same line')
        expected = _state_expects(err)
        hint = _expected_words(expected) if expected else None
        if char in "@#" and hint is not None:
            hint += f"; a sign's paper name is a quoted string, e.g. name \"{char}\""
        return SignSyntaxError(f"unexpected character {char!r}", pos, hint)
    pos = ast.Position(source.file, line, column, source)
    return SignSyntaxError(str(err).splitlines()[0], pos)


def parse(text: str, file: str = "<string>", *, columnar: bool = False) -> ast.Program:
    """Parse one ``.sign`` text (includes are not followed here).

    Parameters
    ----------
    text
        The source text.
    file
        The name used in positions and messages.
    columnar
        Read lines that hold one plain fact each into
        :class:`~semiotics.grammar.facts.FactRun` statements (rows and
        positions by predicate, no syntax tree per fact) rather than clauses;
        :func:`fact_clauses` turns a run into the clauses it stands for.

    Returns
    -------
    Program
        The statements, in order.

    Raises
    ------
    SignSyntaxError
        When the text is not in the language.

    Examples
    --------
    >>> program = parse('sign food { name "F" }\\nis_a(food, object).')
    >>> [type(s).__name__ for s in program.statements]
    ['SignDecl', 'Clause']
    >>> program.statements[1].head.position
    Position(file='<string>', line=2, column=1)
    >>> parse("sign {")
    Traceback (most recent call last):
    ...
    semiotics.errors.SignSyntaxError: <string>:1:6: error: unexpected '{'
        sign {
             ^
    expected a name
    """
    source = ast.Source(file, text)
    # The syntax objects form no cycles: the cyclic collector, run again and
    # again over millions of them, would only make parsing super-linear.
    collecting = gc.isenabled()
    gc.disable()
    try:
        facts, cut, lines_before = _facts_from(text, source, 0, columnar)
        if cut == len(text):
            return ast.Program(file, tuple(facts))
        tail, rest = _fact_suffix(text, source, cut, columnar)
        try:
            statements = cast("tuple[ast.Statement, ...]", _run(text[cut:rest], source, "start", lines_before))
        except SignSyntaxError:
            if rest == len(text):
                raise
            # Where the rules end is a guess: lark reads everything, for its message.
            statements, tail = cast("tuple[ast.Statement, ...]", _run(text[cut:], source, "start", lines_before)), []
        return ast.Program(file, (*facts, *statements, *tail))
    finally:
        if collecting:
            gc.enable()


def parse_lone_atom(text: str, file: str = "<query>") -> ast.Atom:
    """Parse one atom on its own, such as ``sign(?x)`` (no final dot).

    Keywords are names here: an atom may use any predicate, ``sign`` included.

    Examples
    --------
    >>> str(parse_lone_atom("sign(?x)"))
    'sign(?x)'
    """
    return cast(ast.Atom, _run(text, ast.Source(file, text), "lone_atom", 0))


def _run(text: str, source: ast.Source, start: str, lines_before: int) -> Any:
    """Parse ``text`` (the part of ``source`` after its first ``lines_before`` lines) from rule ``start``."""
    parser = _parser()
    try:
        with _LOCK:
            _BUILDER.source = source
            _BUILDER.anonymous_seen = 0
            _BUILDER.line_offset = lines_before
            _BUILDER.depths = {}
            try:
                return parser.parse(text, start=start)
            finally:
                _BUILDER.depths = {}
    except UnexpectedInput as err:
        raise _syntax_error(err, source, lines_before) from None
    except VisitError as err:
        if isinstance(err.orig_exc, SemioticsError):
            raise err.orig_exc from None
        raise


# ---- ground facts without lark ------------------------------------------------
# Files of data are mostly ground facts, one after another; lark spends ~100 us
# on each. The facts at the top of a text (before any other statement) are read
# here with regular expressions that accept exactly what the grammar does for
# them (the terminals are sign.lark's); anything else, or anything unusual (a
# comment inside a fact, an escape in a string), ends the prefix and lark reads
# the rest, from the start of a line, with the line numbers offset.

_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
_ARG_NAME = r"(?:[A-Za-z][A-Za-z0-9_]*|_[A-Za-z0-9_]+)"  # a lone '_' is the anonymous variable
_FLOAT = r"[+-]?(?:[0-9]+\.[0-9]+(?:[eE][+-]?[0-9]+)?|[0-9]+[eE][+-]?[0-9]+)"
_INT = r"[+-]?[0-9]+"
_PLAIN_STRING = rf'"[^"\\\n{_FORBIDDEN}]*"'  # (a forbidden character: lark reads it, and refuses it)
_TERM = rf"(?:{_FLOAT}|{_INT}|{_ARG_NAME}|{_PLAIN_STRING})"
_WS = r"[ \t\f\r\n]*"
_SKIP = re.compile(r"(?:[ \t\f\r\n]+|#[^\n]*)*")


def _atomic(pattern: str, name: str) -> str:
    """``pattern`` matched once, never given back (an atomic group, which
    Python's ``re`` has only from 3.11): a failing match backtracks over
    nothing inside it, so its time stays linear in the text."""
    return rf"(?=(?P<{name}>{pattern}))(?P={name})"


_FACT = re.compile(
    _atomic(_NAME, "name") + _atomic(_WS, "w0")
    + rf"(?:\({_atomic(_WS, 'w1')}(?:(?P<args>{_atomic(_TERM, 't0')}"
    + rf"(?:{_atomic(_WS, 'w2')},{_atomic(_WS, 'w3')}{_TERM})*){_atomic(_WS, 'w4')})?\){_atomic(_WS, 'w5')})?\."
)
_TERMS = re.compile(rf"(?P<float>{_FLOAT})|(?P<int>{_INT})|(?P<name>{_ARG_NAME})|(?P<string>{_PLAIN_STRING})")
# Words that begin another statement where a fact's predicate would stand.
_STATEMENT_KEYWORDS = frozenset({"sign", "query", "include", "world", "learner", "experiment"})


def _offset_of_line(text: str, lines: int) -> int:
    """The offset where the line after the first ``lines`` lines starts."""
    at = 0
    for _ in range(lines):
        at = text.index("\n", at) + 1
    return at


_new = object.__new__
_set = object.__setattr__


def _make(cls: type[Any], fields: dict[str, Any]) -> Any:
    """An instance of a frozen dataclass from all its fields, without the
    per-field ``object.__setattr__`` calls of its ``__init__`` (thousands of
    facts make it worth it; the test checks the trees are equal to lark's)."""
    obj = _new(cls)
    _set(obj, "__dict__", fields)
    return obj


#: What only a statement other than a ground fact holds (the last one ends the rules).
_NOT_IN_FACTS = (":-", "}", "?", "include", "query")


def _fact_suffix(text: str, source: ast.Source, start: int, columnar: bool) -> tuple[list[ast.Statement], int]:
    """The ground facts at the end of ``text``, after the last line from
    ``start`` on that holds what only another statement has (a rule's
    ``:-``, a block's ``}``, ...), and the offset where they start; none, and
    the end, unless every line after that line is read as facts."""
    last = max(text.rfind(marker, start) for marker in _NOT_IN_FACTS)
    begin = text.find("\n", last) + 1 if last >= 0 else 0
    if begin <= start:
        return [], len(text)
    facts, cut, _ = _facts_from(text, source, begin, columnar)
    return (facts, begin) if cut == len(text) and facts else ([], len(text))


def _facts_from(text: str, source: ast.Source, start: int, columnar: bool) -> tuple[list[ast.Statement], int, int]:
    """:func:`_fact_prefix`, its plain lines first read into a run when ``columnar``."""
    if not columnar:
        return _fact_prefix(text, source, start)
    run = scan_facts(source, start)
    rest, cut, lines = _fact_prefix(text, source, run.end)
    return ([cast("ast.Statement", run)] if run.count else []) + rest, cut, lines


def fact_clauses(run: FactRun) -> list[ast.Clause]:
    """The clauses a run of facts stands for, with every term's position, in
    the order they were written (as :func:`parse` gives them without ``columnar``).

    Examples
    --------
    >>> run = parse("edge(a, b).\\nedge(b, c).", columnar=True).statements[0]
    >>> [(str(c), str(c.head.args[1].position)) for c in fact_clauses(run)]
    [('edge(a, b).', '<string>:1:9'), ('edge(b, c).', '<string>:2:9')]
    """
    return cast("list[ast.Clause]", _fact_prefix(run.source.text[:run.end], run.source, run.start)[0])


def _fact_prefix(text: str, source: ast.Source, start: int = 0) -> tuple[list[ast.Statement], int, int]:
    """The ground facts at the top of ``text`` (from ``start``, a line
    start); the offset where the rest starts (a line start, or the end); how
    many lines come before it."""
    file = source.file
    Position, Const, Atom, Clause = ast.Position, ast.Const, ast.Atom, ast.Clause
    found: list[tuple[int, int, ast.Clause]] = []  # (start, end, fact)
    line, line_start, seen = text.count("\n", 0, start) + 1, start, start

    def position(at: int) -> ast.Position:
        nonlocal line, line_start, seen
        newlines = text.count("\n", seen, at)
        if newlines:
            line += newlines
            line_start = text.rindex("\n", seen, at) + 1
        seen = at
        return _make(Position, {"file": file, "line": line, "column": at - line_start + 1, "source": source})

    at = start
    while True:
        at = _SKIP.match(text, at).end()  # type: ignore[union-attr]
        if at == len(text):
            return [f for _, _, f in found], at, 0
        match = _FACT.match(text, at)
        if match is None or match.group("name") in _STATEMENT_KEYWORDS:
            break
        head_at = position(at)
        args: list[ast.Term] = []
        in_range = True
        text_args = match.group("args")
        if text_args:
            base = match.start("args")
            if '"' not in text_args and "\n" not in match.group(0):
                # One line, no strings: the terms are the parts between commas
                # (the pattern has checked each), their columns counted from the head's.
                column = base - line_start + 1
                for part in text_args.split(","):
                    value = part.strip(" \t\f\r")
                    where = _new(Position)
                    _set(where, "__dict__", {"file": file, "line": line,
                                             "column": column + len(part) - len(part.lstrip(" \t\f\r")),
                                             "source": source})
                    column += len(part) + 1
                    first = value[0]
                    constant: ast.Value
                    if first.isalpha() or first == "_":
                        constant = value
                    elif "." in value or "e" in value or "E" in value:
                        constant = float(value)
                        in_range = math.isfinite(constant)
                    else:
                        in_range = len(value.lstrip("+-").lstrip("0")) <= 19 and INT64_MIN <= int(value) <= INT64_MAX
                        constant = int(value) if in_range else 0
                    if not in_range:
                        break
                    term_const = _new(Const)
                    _set(term_const, "__dict__", {"value": constant, "position": where})
                    args.append(term_const)
            else:
                one_line = "\n" not in match.group(0)  # then a term's line is the head's: no counting
                for term in _TERMS.finditer(text_args):
                    kind, value = term.lastgroup, term.group()
                    if one_line:
                        where = _make(Position, {"file": file, "line": line,
                                                 "column": base + term.start() - line_start + 1, "source": source})
                    else:
                        where = position(base + term.start())
                    if kind == "float":
                        constant = float(value)
                        in_range = math.isfinite(constant)
                    elif kind == "int":
                        # Out of 64 bits: lark reads it again and reports it.
                        in_range = len(value.lstrip("+-").lstrip("0")) <= 19 and INT64_MIN <= int(value) <= INT64_MAX
                        constant = int(value) if in_range else 0
                    elif kind == "string":
                        constant = ast.Text(value[1:-1])
                    else:
                        constant = value
                    if not in_range:
                        break
                    args.append(_make(Const, {"value": constant, "position": where}))
        if not in_range:
            break
        head = _make(Atom, {"predicate": match.group("name"), "args": tuple(args), "position": head_at})
        found.append((at, match.end(), _make(Clause, {"head": head, "body": (), "position": head_at})))
        at = match.end()
    # The rest starts at the start of the line where reading stopped; a fact
    # that reaches past that point is left to lark.
    cut = text.rfind("\n", 0, at) + 1
    while found and found[-1][1] > cut:
        first = found.pop()[0]
        cut = min(cut, text.rfind("\n", 0, first) + 1)
    return [f for _, _, f in found], cut, text.count("\n", 0, cut)
