"""The model (IR) of hyauto: expressions and declarations as frozen dataclasses."""

from hyauto.model.expr import (
    ArrayLit,
    Binary,
    BoolLit,
    Call,
    Cond,
    Expr,
    Index,
    Member,
    Name,
    Num,
    Quant,
    Unary,
)
from hyauto.model.ir import (
    Arg,
    Assign,
    Automaton,
    Channel,
    Comment,
    Const,
    Domain,
    Edge,
    Flow,
    Function,
    Instance,
    Mode,
    Model,
    Param,
    Property,
    Select,
    Sync,
    System,
    TemplateParam,
    Variable,
)

__all__ = [
    "Arg", "ArrayLit", "Assign", "Automaton", "Binary", "BoolLit", "Call", "Channel", "Comment",
    "Comment", "Cond", "Const", "Domain", "Edge", "Expr", "Flow", "Function", "Index", "Instance",
    "Member", "Mode", "Model", "Name", "Num", "Param", "Property", "Quant", "Select",
    "Sync", "System", "TemplateParam", "Unary", "Variable",
]
