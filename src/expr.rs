//! Small arithmetic expressions: `2 * kf`, `-l2`, `sqrt(k / m) / (2 * pi)`, `mode_freq(1)`.
//!
//! Grammar (usual precedence, `^` right-associative):
//! `expr := term (('+'|'-') term)*`, `term := unary (('*'|'/') unary)*`,
//! `unary := '-' unary | power`, `power := atom ('^' unary)?`,
//! `atom := NUMBER | NAME | NAME '(' [expr (',' expr)*] ')' | '(' expr ')'`.
//! Names may contain `.` so that `x(body.front)` parses. Evaluation is delegated to a
//! [`Context`] that resolves names and functions, so the same parser serves model values,
//! output definitions and lesson answers.
//!
//! Limits: a tree has at most [`MAX_NODES`] nodes and is at most [`MAX_TREE_DEPTH`] levels
//! deep (a flat sum `1+1+…` of n terms is a left-leaning tree of depth n, and evaluating,
//! printing and even dropping a tree recurse once a level), so no file or answer can overflow
//! the stack; past a limit the parser stops with a message at the offending offset.

use std::fmt;

/// A parsed expression.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    Num(f64),
    Name(String),
    Neg(Box<Expr>),
    Bin(Op, Box<Expr>, Box<Expr>),
    Call(String, Vec<Expr>),
}

/// A binary operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

/// A parse or evaluation error; `offset` is a byte offset into the expression text.
#[derive(Debug, Clone, PartialEq)]
pub struct ExprError {
    pub offset: usize,
    pub message: String,
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ExprError {}

/// Resolves names and function calls during evaluation.
pub trait Context {
    /// The value of a bare name, or an error message.
    fn name(&self, name: &str) -> Result<f64, String>;
    /// The value of a call `name(args)`; `args` are unevaluated so a function may take names.
    fn call(&self, name: &str, args: &[Expr]) -> Result<f64, String> {
        let vals: Result<Vec<f64>, String> = args
            .iter()
            .map(|a| eval(a, self).map_err(|e| e.message))
            .collect();
        builtin(name, &vals?)
    }
}

/// The built-in functions: `sqrt`, `abs`, `min`, `max`, `exp`, `ln`, `log10`, `sin`, `cos`, `pi()`.
pub fn builtin(name: &str, v: &[f64]) -> Result<f64, String> {
    let one = |f: fn(f64) -> f64| {
        if v.len() == 1 {
            Ok(f(v[0]))
        } else {
            Err(format!("{name}() takes one argument, got {}", v.len()))
        }
    };
    match name {
        "sqrt" => one(f64::sqrt),
        "abs" => one(f64::abs),
        "exp" => one(f64::exp),
        "ln" => one(f64::ln),
        "log10" => one(f64::log10),
        "sin" => one(f64::sin),
        "cos" => one(f64::cos),
        "min" | "max" if v.len() >= 2 => {
            Ok(v.iter()
                .copied()
                .fold(v[0], |a, b| if name == "min" { a.min(b) } else { a.max(b) }))
        }
        "min" | "max" => Err(format!("{name}() takes at least two arguments")),
        "pi" if v.is_empty() => Ok(std::f64::consts::PI),
        _ => Err(format!("unknown function '{name}'")),
    }
}

/// A context with only numbers and built-ins, plus a table of named values.
pub struct Table<'a>(pub &'a dyn Fn(&str) -> Option<f64>);

impl Context for Table<'_> {
    fn name(&self, name: &str) -> Result<f64, String> {
        if name == "pi" {
            return Ok(std::f64::consts::PI);
        }
        (self.0)(name).ok_or_else(|| format!("unknown parameter '{name}'"))
    }
}

/// Evaluates `e` in `ctx`; a non-finite result is an error.
pub fn eval(e: &Expr, ctx: &(impl Context + ?Sized)) -> Result<f64, ExprError> {
    let err = |message: String| ExprError { offset: 0, message };
    let v = match e {
        Expr::Num(x) => *x,
        Expr::Name(n) => ctx.name(n).map_err(err)?,
        Expr::Neg(a) => -eval(a, ctx)?,
        Expr::Bin(op, a, b) => {
            let (a, b) = (eval(a, ctx)?, eval(b, ctx)?);
            match op {
                Op::Add => a + b,
                Op::Sub => a - b,
                Op::Mul => a * b,
                Op::Div => a / b,
                Op::Pow => a.powf(b),
            }
        }
        Expr::Call(n, args) => ctx.call(n, args).map_err(err)?,
    };
    if v.is_finite() {
        Ok(v)
    } else {
        Err(err(format!("expression is not finite ({v})")))
    }
}

/// Parses an expression.
pub fn parse(src: &str) -> Result<Expr, ExprError> {
    let mut p = Parser {
        s: src.as_bytes(),
        i: 0,
        depth: 0,
        nodes: 0,
    };
    let (e, _) = p.expr()?;
    p.ws();
    if p.i < p.s.len() {
        return Err(p.error(format!("unexpected '{}'", p.s[p.i] as char)));
    }
    Ok(e)
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
    /// Nesting depth, limited so that a hostile file cannot overflow the stack.
    depth: usize,
    /// Nodes built so far, limited by [`MAX_NODES`].
    nodes: usize,
}

/// Parser recursion limit (parentheses, signs, powers).
const MAX_DEPTH: usize = 100;
/// The most nodes (numbers, names, operators, calls) one expression may have.
pub const MAX_NODES: usize = 10_000;
/// The deepest tree one expression may build: a chain of 200 `+` is the longest flat sum.
pub const MAX_TREE_DEPTH: usize = 200;

/// A subtree and its depth (a leaf is 1).
type Sub = (Expr, usize);

impl Parser<'_> {
    fn error(&self, message: String) -> ExprError {
        ExprError {
            offset: self.i,
            message,
        }
    }
    /// Counts one node of depth `depth`, refusing past the limits.
    fn node(&mut self, e: Expr, depth: usize) -> Result<Sub, ExprError> {
        self.nodes += 1;
        if self.nodes > MAX_NODES {
            return Err(self.error(format!(
                "expression is too long (more than {MAX_NODES} terms); split it into parameters"
            )));
        }
        if depth > MAX_TREE_DEPTH {
            return Err(self.error(format!(
                "expression is too long or nested too deeply (more than {MAX_TREE_DEPTH} \
                 levels); split it into parameters"
            )));
        }
        Ok((e, depth))
    }
    fn bin(&mut self, op: Op, (a, da): Sub, (b, db): Sub) -> Result<Sub, ExprError> {
        self.node(Expr::Bin(op, Box::new(a), Box::new(b)), da.max(db) + 1)
    }
    fn ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }
    fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.s.get(self.i).copied()
    }
    fn eat(&mut self, c: u8) -> bool {
        if self.peek() == Some(c) {
            self.i += 1;
            true
        } else {
            false
        }
    }
    fn expr(&mut self) -> Result<Sub, ExprError> {
        let mut a = self.term()?;
        loop {
            let op = match self.peek() {
                Some(b'+') => Op::Add,
                Some(b'-') => Op::Sub,
                _ => return Ok(a),
            };
            self.i += 1;
            let b = self.term()?;
            a = self.bin(op, a, b)?;
        }
    }
    fn term(&mut self) -> Result<Sub, ExprError> {
        let mut a = self.unary()?;
        loop {
            let op = match self.peek() {
                Some(b'*') => Op::Mul,
                Some(b'/') => Op::Div,
                _ => return Ok(a),
            };
            self.i += 1;
            let b = self.unary()?;
            a = self.bin(op, a, b)?;
        }
    }
    fn unary(&mut self) -> Result<Sub, ExprError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self.error("expression is nested too deeply".into()));
        }
        let r = self.unary_inner();
        self.depth -= 1;
        r
    }
    fn unary_inner(&mut self) -> Result<Sub, ExprError> {
        if self.eat(b'-') {
            let (a, d) = self.unary()?;
            return self.node(Expr::Neg(Box::new(a)), d + 1);
        }
        if self.eat(b'+') {
            return self.unary();
        }
        let a = self.atom()?;
        if self.eat(b'^') {
            let b = self.unary()?;
            return self.bin(Op::Pow, a, b);
        }
        Ok(a)
    }
    fn atom(&mut self) -> Result<Sub, ExprError> {
        match self.peek() {
            None => Err(self.error("expression ends too early".into())),
            Some(b'(') => {
                self.i += 1;
                let e = self.expr()?;
                if !self.eat(b')') {
                    return Err(self.error("missing ')'".into()));
                }
                Ok(e)
            }
            Some(c) if c.is_ascii_digit() || c == b'.' => {
                let start = self.i;
                while self.i < self.s.len()
                    && (self.s[self.i].is_ascii_digit() || self.s[self.i] == b'.')
                {
                    self.i += 1;
                }
                if self.i < self.s.len() && (self.s[self.i] | 0x20) == b'e' {
                    let save = self.i;
                    self.i += 1;
                    if self.i < self.s.len() && matches!(self.s[self.i], b'+' | b'-') {
                        self.i += 1;
                    }
                    if self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                        while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                            self.i += 1;
                        }
                    } else {
                        self.i = save;
                    }
                }
                let text = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
                let x = text.parse::<f64>().map_err(|_| ExprError {
                    offset: start,
                    message: format!("'{text}' is not a number"),
                })?;
                self.node(Expr::Num(x), 1)
            }
            Some(c) if c.is_ascii_alphabetic() || c == b'_' => {
                let start = self.i;
                while self.i < self.s.len()
                    && (self.s[self.i].is_ascii_alphanumeric()
                        || matches!(self.s[self.i], b'_' | b'.'))
                {
                    self.i += 1;
                }
                let name = String::from_utf8_lossy(&self.s[start..self.i]).into_owned();
                if self.eat(b'(') {
                    let mut args = Vec::new();
                    let mut depth = 1;
                    if !self.eat(b')') {
                        loop {
                            let (a, d) = self.expr()?;
                            args.push(a);
                            depth = depth.max(d + 1);
                            if self.eat(b')') {
                                break;
                            }
                            if !self.eat(b',') {
                                return Err(self.error("expected ',' or ')'".into()));
                            }
                        }
                    }
                    self.node(Expr::Call(name, args), depth)
                } else {
                    self.node(Expr::Name(name), 1)
                }
            }
            Some(c) => Err(self.error(format!("unexpected '{}'", c as char))),
        }
    }
}

impl fmt::Display for Expr {
    /// Prints with minimal parentheses, `·` for products.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fn prec(e: &Expr) -> u8 {
            match e {
                Expr::Bin(Op::Add | Op::Sub, ..) => 1,
                Expr::Bin(Op::Mul | Op::Div, ..) => 2,
                Expr::Neg(_) => 3,
                Expr::Bin(Op::Pow, ..) => 4,
                _ => 5,
            }
        }
        fn side(f: &mut fmt::Formatter<'_>, e: &Expr, min: u8) -> fmt::Result {
            if prec(e) < min {
                write!(f, "({e})")
            } else {
                write!(f, "{e}")
            }
        }
        match self {
            Expr::Num(x) => write!(f, "{}", crate::fmt_num(*x)),
            Expr::Name(n) => f.write_str(n),
            Expr::Neg(a) => {
                f.write_str("−")?;
                side(f, a, 3)
            }
            Expr::Bin(op, a, b) => {
                let (s, p) = match op {
                    Op::Add => (" + ", 1),
                    Op::Sub => (" − ", 1),
                    Op::Mul => ("·", 2),
                    Op::Div => ("/", 2),
                    Op::Pow => ("^", 4),
                };
                side(f, a, p)?;
                f.write_str(s)?;
                side(f, b, p + 1)
            }
            Expr::Call(n, args) => {
                write!(f, "{n}(")?;
                for (i, a) in args.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{a}")?;
                }
                f.write_str(")")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(s: &str) -> f64 {
        let names = |n: &str| match n {
            "k" => Some(4.0),
            "m" => Some(1.0),
            _ => None,
        };
        eval(&parse(s).unwrap(), &Table(&names)).unwrap()
    }

    #[test]
    fn precedence_and_functions() {
        assert_eq!(ev("1 + 2 * 3"), 7.0);
        assert_eq!(ev("-2 ^ 2"), -4.0);
        assert_eq!(ev("2 ^ 3 ^ 2"), 512.0);
        assert_eq!(ev("(1 + 2) * 3"), 9.0);
        assert_eq!(ev("sqrt(k / m)"), 2.0);
        assert_eq!(ev("1.5e3"), 1500.0);
        assert_eq!(ev("max(1, k, 3)"), 4.0);
        assert!((ev("2 * pi") - std::f64::consts::TAU).abs() < 1e-15);
    }

    #[test]
    fn errors_point_at_the_problem() {
        assert_eq!(parse("2 * * k").unwrap_err().offset, 4);
        assert!(parse("(1 + 2").unwrap_err().message.contains("')'"));
        let none = |_: &str| None;
        let e = eval(&parse("q + 1").unwrap(), &Table(&none)).unwrap_err();
        assert!(e.message.contains("unknown parameter 'q'"));
        assert!(eval(&parse("1 / 0").unwrap(), &Table(&none)).is_err());
        let deep = format!("{}1{}", "(".repeat(100_000), ")".repeat(100_000));
        assert!(parse(&deep).unwrap_err().message.contains("nested"));
        assert!(parse(&"-".repeat(100_000)).is_err());
    }

    #[test]
    fn long_flat_sums_and_wide_calls_are_refused_not_overflowed() {
        // 200 terms is the longest flat sum (a chain of 199 '+' plus its leaves: depth 200).
        let ok = vec!["1"; 200].join("+");
        assert_eq!(ev(&ok), 200.0);
        let e = parse(&vec!["1"; 201].join("+")).unwrap_err();
        assert!(e.message.contains("too long"), "{}", e.message);
        // The offset is where the tree got too deep: after the 201st term.
        assert_eq!(e.offset, 401);
        let flat = vec!["1"; 50_000].join("+");
        assert!(parse(&flat).unwrap_err().message.contains("too long"));
        let wide = format!("max({})", vec!["1"; 20_000].join(","));
        let e = parse(&wide).unwrap_err();
        assert!(e.message.contains("more than 10000 terms"), "{}", e.message);
    }
}
