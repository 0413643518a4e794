//! Built-in functions and operators against OpenSCAD 2021.01.
//!
//! Each row of [`TABLE`] is an OpenSCAD expression, the text `echo(<expr>);` prints after
//! `ECHO: `, and the warnings printed before that line, with their " in file F, line N" removed.
//! The expected texts were obtained from `openscad -o x.echo` (OpenSCAD 2021.01, Debian) on a file
//! of `echo(<expr>);` lines; [`oracle_agrees_with_the_table`] re-runs that whenever `openscad` is
//! installed, so the table cannot drift from the oracle.
//!
//! The rows are parsed with scadbeam's parser and evaluated by the small evaluator below, which
//! knows only literals, vectors, ranges, operators, `?:`, indexing, members, function literals
//! and calls of built-ins: it calls `eval::ops` and `eval::builtins::call` directly.

mod common;

use std::process::Command;
use std::rc::Rc;

use scadbeam::diag::FileId;
use scadbeam::eval::builtins::{self, Arg};
use scadbeam::eval::ops;
use scadbeam::eval::value::{Closure, Range, Value};
use scadbeam::syntax::{
    self,
    ast::{BinOp, Element, Expr, ExprKind, StmtKind},
};

/// (expression, what `echo` prints after `ECHO: `, warnings before it without location).
/// Values from `openscad -o x.echo` (2021.01).
#[rustfmt::skip]
const TABLE: &[(&str, &str, &str)] = &[
    (r#"1 + 2"#, r#"3"#, r#""#),
    (r#"1.5 - 3"#, r#"-1.5"#, r#""#),
    (r#"[1,2,3] + [10,20]"#, r#"[11, 22]"#, r#""#),
    (r#"[1,2] - [1]"#, r#"[0]"#, r#""#),
    (r#"[[1,2],[3,4]] + [[10,20],[30]]"#, r#"[[11, 22], [33]]"#, r#""#),
    (r#"[1,"a"] + [2,3]"#, r#"[3, undef]"#, r#""#),
    (r#"[1,2] + [1,[2]]"#, r#"[2, undef]"#, r#""#),
    (r#"[] + []"#, r#"[]"#, r#""#),
    (r#""a" + "b""#, r#"undef"#, r#"WARNING: undefined operation (string + string)"#),
    (r#""a" + 1"#, r#"undef"#, r#"WARNING: undefined operation (string + number)"#),
    (r#"1 + "a""#, r#"undef"#, r#"WARNING: undefined operation (number + string)"#),
    (r#"true + 1"#, r#"undef"#, r#"WARNING: undefined operation (bool + number)"#),
    (r#"undef + 1"#, r#"undef"#, r#"WARNING: undefined operation (undefined + number)"#),
    (r#"[1] + 1"#, r#"undef"#, r#"WARNING: undefined operation (vector + number)"#),
    (r#"1 - [1]"#, r#"undef"#, r#"WARNING: undefined operation (number - vector)"#),
    (r#"[1:3] + 1"#, r#"undef"#, r#"WARNING: undefined operation (range + number)"#),
    (r#"2 * 3"#, r#"6"#, r#""#),
    (r#"[1,2] * 2"#, r#"[2, 4]"#, r#""#),
    (r#"2 * [1,[2,3]]"#, r#"[2, [4, 6]]"#, r#""#),
    (r#"["a",1] * 2"#, r#"[undef, 2]"#, r#""#),
    (r#"[] * 2"#, r#"[]"#, r#""#),
    (r#""a" * 2"#, r#"undef"#, r#"WARNING: undefined operation (string * number)"#),
    (r#"[1,2] * [3,4]"#, r#"11"#, r#""#),
    (r#"[1,2,3] * [4,5,6]"#, r#"32"#, r#""#),
    (r#"[1,2] * [1]"#, r#"undef"#, r#"WARNING: vector*vector requires matching lengths (2 != 1)"#),
    (r#"[] * []"#, r#"undef"#, r#"WARNING: Multiplication is undefined on empty vectors"#),
    (r#"[1] * []"#, r#"undef"#, r#"WARNING: Multiplication is undefined on empty vectors"#),
    (r#"[1,"a"] * [3,4]"#, r#"undef"#, r#"WARNING: undefined operation (string * number)"#),
    (r#"[1,2] * [5,[1]]"#, r#"undef"#, r#"WARNING: undefined operation (number * vector)"#),
    (r#"[[1,2],[3,4]] * [1,2]"#, r#"[5, 11]"#, r#""#),
    (r#"[[1,2],[3,4]] * [1,2,3]"#, r#"undef"#, r#"WARNING: matrix*vector requires matrix column count to match vector length (2 != 3)"#),
    (r#"[[1,2],[3,4]] * [1,"a"]"#, r#"undef"#, r#"WARNING: Vector must contain only numbers. Problem at index 1"#),
    (r#"[[1,"x"],[3,4]] * [1,2]"#, r#"undef"#, r#"WARNING: Matrix must contain only numbers. Problem at row 0, col 1"#),
    (r#"[[1,2],3] * [1,2]"#, r#"undef"#, r#"WARNING: Matrix must be rectangular. Problem at row 1"#),
    (r#"[[1,2],[3,4],[1]] * [1,2]"#, r#"undef"#, r#"WARNING: Matrix must be rectangular. Problem at row 2"#),
    (r#"[[]] * [1]"#, r#"undef"#, r#"WARNING: matrix*vector requires matrix column count to match vector length (0 != 1)"#),
    (r#"[1,2] * [[1,2],[3,4]]"#, r#"[7, 10]"#, r#""#),
    (r#"[1,2,3] * [[1,2],[3,4]]"#, r#"undef"#, r#"WARNING: vector*matrix requires vector length to match matrix row count (3 != 2)"#),
    (r#"[1,2] * [[1,2],[3]]"#, r#"undef"#, "WARNING: Matrix must be rectangular. Problem at row 1\nWARNING: Matrix must be rectangular. Problem at row 1"),
    (r#"[1,2] * [[1,2],3]"#, r#"undef"#, "WARNING: Matrix must be rectangular. Problem at row 1\nWARNING: Matrix must be rectangular. Problem at row 1"),
    (r#"[1,2] * [[1,"a"],[3,4]]"#, r#"undef"#, "WARNING: Matrix must contain only numbers. Problem at row 0, col 1\nWARNING: Matrix must contain only numbers. Problem at row 0, col 1"),
    (r#"[1,"a"] * [[1,2],[3,4]]"#, r#"undef"#, "WARNING: Vector must contain only numbers. Problem at index 1\nWARNING: Vector must contain only numbers. Problem at index 1"),
    (r#"[1,2] * [[],[]]"#, r#"[]"#, r#""#),
    (r#"[1,2] * [[1,2],[3,4,5]]"#, r#"undef"#, "WARNING: Matrix must be rectangular. Problem at row 1\nWARNING: Matrix must be rectangular. Problem at row 1"),
    (r#"[[1,2],[3,4]] * [[1,2],[3,4]]"#, r#"[[7, 10], [15, 22]]"#, r#""#),
    (r#"[[1,2,3],[4,5,6]] * [[1,2],[3,4],[5,6]]"#, r#"[[22, 28], [49, 64]]"#, r#""#),
    (r#"[[1],[2]] * [[]]"#, r#"[[], []]"#, r#""#),
    (r#"[[1,2],[3,4]] * [[1,2,3]]"#, r#"undef"#, r#"WARNING: matrix*matrix requires left operand column count to match right operand row count (2 != 1)"#),
    (r#"[[1,2],[3,4,5]] * [[1,2],[3,4]]"#, r#"undef"#, r#"WARNING: matrix*matrix left operand row length does not match right operand row count (3 != 2) at row 1"#),
    (r#"[[1,2],"a"] * [[1,2],[3,4]]"#, r#"undef"#, r#"WARNING: matrix*matrix left operand row length does not match right operand row count (0 != 2) at row 1"#),
    (r#"[[1,2],[3,4]] * [[1,2],[3,"x"]]"#, r#"undef"#, "WARNING: Matrix must contain only numbers. Problem at row 1, col 1\nWARNING: Matrix must contain only numbers. Problem at row 1, col 1\n\twhile processing left operand at row 0"),
    (r#"[[1,2],[3,4]] * [[1,2],"x"]"#, r#"undef"#, "WARNING: Matrix must be rectangular. Problem at row 1\nWARNING: Matrix must be rectangular. Problem at row 1\n\twhile processing left operand at row 0"),
    (r#"["a"] * ["b"]"#, r#"undef"#, r#"WARNING: undefined vector*vector multiplication where first elements are types string and string"#),
    (r#"["a",2] * [[1,2],[3,4]]"#, r#"undef"#, r#"WARNING: undefined vector*vector multiplication where first elements are types string and vector"#),
    (r#"[undef] * [1]"#, r#"undef"#, r#"WARNING: undefined vector*vector multiplication where first elements are types undefined and number"#),
    (r#"[[1]] * ["a"]"#, r#"undef"#, r#"WARNING: undefined vector*vector multiplication where first elements are types vector and string"#),
    (r#"[true] * [1]"#, r#"undef"#, r#"WARNING: undefined vector*vector multiplication where first elements are types bool and number"#),
    (r#"7 / 2"#, r#"3.5"#, r#""#),
    (r#"1 / 0"#, r#"inf"#, r#""#),
    (r#"-1 / 0"#, r#"-inf"#, r#""#),
    (r#"0 / 0"#, r#"nan"#, r#""#),
    (r#"[1,2] / 2"#, r#"[0.5, 1]"#, r#""#),
    (r#"[[1,2],4] / 2"#, r#"[[0.5, 1], 2]"#, r#""#),
    (r#"2 / [1,0,"a"]"#, r#"[2, inf, undef]"#, r#""#),
    (r#"1 / [[1,2],4]"#, r#"[[1, 0.5], 0.25]"#, r#""#),
    (r#"[1,2] / [1,2]"#, r#"undef"#, r#"WARNING: undefined operation (vector / vector)"#),
    (r#""a" / 2"#, r#"undef"#, r#"WARNING: undefined operation (string / number)"#),
    (r#"5 % 3"#, r#"2"#, r#""#),
    (r#"-5 % 3"#, r#"-2"#, r#""#),
    (r#"5.5 % 2"#, r#"1.5"#, r#""#),
    (r#"5 % 0"#, r#"nan"#, r#""#),
    (r#"5 % -3"#, r#"2"#, r#""#),
    (r#"[5] % 2"#, r#"undef"#, r#"WARNING: undefined operation (vector % number)"#),
    (r#""a" % 2"#, r#"undef"#, r#"WARNING: undefined operation (string % number)"#),
    (r#"2 ^ 10"#, r#"1024"#, r#""#),
    (r#"2 ^ 0.5"#, r#"1.41421"#, r#""#),
    (r#"(-8) ^ (1/3)"#, r#"nan"#, r#""#),
    (r#"0 ^ -1"#, r#"inf"#, r#""#),
    (r#"[2] ^ 2"#, r#"undef"#, r#"WARNING: undefined operation (vector ^ number)"#),
    (r#""a" ^ 2"#, r#"undef"#, r#"WARNING: undefined operation (string ^ number)"#),
    (r#"-[1,[2,"a"]]"#, r#"[-1, [-2, undef]]"#, r#""#),
    (r#"-"a""#, r#"undef"#, r#"WARNING: undefined operation (-string)"#),
    (r#"-[1:3]"#, r#"undef"#, r#"WARNING: undefined operation (-range)"#),
    (r#"-true"#, r#"undef"#, r#"WARNING: undefined operation (-bool)"#),
    (r#"-undef"#, r#"undef"#, r#"WARNING: undefined operation (-undefined)"#),
    (r#"!"a""#, r#"false"#, r#""#),
    (r#"!"""#, r#"true"#, r#""#),
    (r#"!0"#, r#"true"#, r#""#),
    (r#"!undef"#, r#"true"#, r#""#),
    (r#"![]"#, r#"true"#, r#""#),
    (r#"![1:3]"#, r#"false"#, r#""#),
    (r#"!true"#, r#"false"#, r#""#),
    (r#"+"a""#, r#""a""#, r#""#),
    (r#"+[1,2]"#, r#"[1, 2]"#, r#""#),
    (r#"1 < 2"#, r#"true"#, r#""#),
    (r#"2 <= 2"#, r#"true"#, r#""#),
    (r#"3 > 4"#, r#"false"#, r#""#),
    (r#"2 >= 2"#, r#"true"#, r#""#),
    (r#""abc" < "abd""#, r#"true"#, r#""#),
    (r#""b" > "abc""#, r#"true"#, r#""#),
    (r#""a" <= "a""#, r#"true"#, r#""#),
    (r#""" >= "a""#, r#"false"#, r#""#),
    (r#"true < false"#, r#"false"#, r#""#),
    (r#"false < true"#, r#"true"#, r#""#),
    (r#"true >= true"#, r#"true"#, r#""#),
    (r#"[1,2] < [1,2,3]"#, r#"true"#, r#""#),
    (r#"[1,2] < [1,2]"#, r#"false"#, r#""#),
    (r#"[1,2] <= [1,2]"#, r#"true"#, r#""#),
    (r#"[2] > [1,5]"#, r#"true"#, r#""#),
    (r#"[1,2] >= [1,3]"#, r#"false"#, r#""#),
    (r#"[] < [1]"#, r#"true"#, r#""#),
    (r#"[] < []"#, r#"false"#, r#""#),
    (r#"[1] < ["a"]"#, r#"undef"#, "WARNING: undefined operation (number < string)\n\tin vector comparison at index 0"),
    (r#"[1,2] < [1,"a"]"#, r#"undef"#, "WARNING: undefined operation (number < string)\n\tin vector comparison at index 1"),
    (r#"[[1,"a"]] < [[1,2]]"#, r#"undef"#, "WARNING: undefined operation (string < number)\n\tin vector comparison at index 1\n\tin vector comparison at index 0"),
    (r#"[1,2] <= [1,"a"]"#, r#"undef"#, "WARNING: undefined operation (string < number)\n\tin vector comparison at index 1"),
    (r#"[1,2] > [1,"a"]"#, r#"undef"#, "WARNING: undefined operation (string < number)\n\tin vector comparison at index 1"),
    (r#"[1,2] >= [1,"a"]"#, r#"undef"#, "WARNING: undefined operation (number < string)\n\tin vector comparison at index 1"),
    (r#"[1,"a"] > [1,2]"#, r#"undef"#, "WARNING: undefined operation (number < string)\n\tin vector comparison at index 1"),
    (r#"[2,"a"] < [1,2]"#, r#"false"#, r#""#),
    (r#"[undef] < [undef]"#, r#"undef"#, "WARNING: operation undefined (undefined < undefined)\n\tin vector comparison at index 0"),
    (r#"[1:3] < [1:4]"#, r#"true"#, r#""#),
    (r#"[1:3] <= [1:3]"#, r#"true"#, r#""#),
    (r#"[1:3] > [0:3]"#, r#"true"#, r#""#),
    (r#"[1:3] >= [1:4]"#, r#"false"#, r#""#),
    (r#"1 < "a""#, r#"undef"#, r#"WARNING: undefined operation (number < string)"#),
    (r#"[1,2] < 3"#, r#"undef"#, r#"WARNING: undefined operation (vector < number)"#),
    (r#"undef < undef"#, r#"undef"#, r#"WARNING: operation undefined (undefined < undefined)"#),
    (r#"undef <= undef"#, r#"undef"#, r#"WARNING: operation undefined (undefined <= undefined)"#),
    (r#"undef > undef"#, r#"undef"#, r#"WARNING: operation undefined (undefined > undefined)"#),
    (r#"undef >= undef"#, r#"undef"#, r#"WARNING: operation undefined (undefined >= undefined)"#),
    (r#"undef < 1"#, r#"undef"#, r#"WARNING: undefined operation (undefined < number)"#),
    (r#"true < 1"#, r#"undef"#, r#"WARNING: undefined operation (bool < number)"#),
    (r#"(function(x) x) < (function(x) x)"#, r#"undef"#, r#"WARNING: operation undefined (function < function)"#),
    (r#"(function(x) x) >= (function(x) x)"#, r#"undef"#, r#"WARNING: operation undefined (function >= function)"#),
    (r#"0/0 < 1"#, r#"false"#, r#""#),
    (r#"1 == 1"#, r#"true"#, r#""#),
    (r#"2 == 2.0"#, r#"true"#, r#""#),
    (r#"-0 == 0"#, r#"true"#, r#""#),
    (r#"0/0 == 0/0"#, r#"false"#, r#""#),
    (r#""a" == "a""#, r#"true"#, r#""#),
    (r#""a" == "b""#, r#"false"#, r#""#),
    (r#"1 == "1""#, r#"false"#, r#""#),
    (r#"true == 1"#, r#"false"#, r#""#),
    (r#"undef == undef"#, r#"true"#, r#""#),
    (r#"undef == 0"#, r#"false"#, r#""#),
    (r#"[] == []"#, r#"true"#, r#""#),
    (r#"[1,[2,3]] == [1,[2,3]]"#, r#"true"#, r#""#),
    (r#"[1,2] == [1,2,3]"#, r#"false"#, r#""#),
    (r#"[0/0] == [0/0]"#, r#"false"#, r#""#),
    (r#"[1:3] == [1:3]"#, r#"true"#, r#""#),
    (r#"[1:1:3] == [1:1:3.5]"#, r#"true"#, r#""#),
    (r#"[1:0:3] == [1:0:3]"#, r#"true"#, r#""#),
    (r#"[1:2] == [1,2]"#, r#"false"#, r#""#),
    (r#"1 != 1"#, r#"false"#, r#""#),
    (r#"1 != "1""#, r#"true"#, r#""#),
    (r#"[1:3] != [1:3]"#, r#"false"#, r#""#),
    (r#"[1,2][0]"#, r#"1"#, r#""#),
    (r#"[1,2][1.7]"#, r#"2"#, r#""#),
    (r#"[1,2][-0.5]"#, r#"1"#, r#""#),
    (r#"[1,2][-1]"#, r#"undef"#, r#""#),
    (r#"[1,2][5]"#, r#"undef"#, r#""#),
    (r#"[1,2][4294967295]"#, r#"undef"#, r#""#),
    (r#"[1,2][1e10]"#, r#"undef"#, r#""#),
    (r#"[1,2][1/0]"#, r#"undef"#, r#""#),
    (r#"[1,2][0/0]"#, r#"undef"#, r#""#),
    (r#"[1,2]["a"]"#, r#"undef"#, r#""#),
    (r#"[1,2][undef]"#, r#"undef"#, r#""#),
    (r#""abc"[1]"#, r#""b""#, r#""#),
    (r#""abc"[5]"#, r#"undef"#, r#""#),
    (r#""héllo"[1]"#, r#""é""#, r#""#),
    (r#""abc"[true]"#, r#"undef"#, r#""#),
    (r#"undef[0]"#, r#"undef"#, r#""#),
    (r#"5[0]"#, r#"undef"#, r#""#),
    (r#"[1:3][0]"#, r#"1"#, r#""#),
    (r#"[1:2:3][1]"#, r#"2"#, r#""#),
    (r#"[1:3][2]"#, r#"3"#, r#""#),
    (r#"[1:3][3]"#, r#"undef"#, r#""#),
    (r#"[1:3][-1]"#, r#"undef"#, r#""#),
    (r#"[1:3][0.5]"#, r#"1"#, r#""#),
    (r#"[1,2,3].x"#, r#"1"#, r#""#),
    (r#"[1,2,3].y"#, r#"2"#, r#""#),
    (r#"[1,2,3].z"#, r#"3"#, r#""#),
    (r#"[1,2].z"#, r#"undef"#, r#""#),
    (r#"[1:2:5].begin"#, r#"1"#, r#""#),
    (r#"[1:2:5].step"#, r#"2"#, r#""#),
    (r#"[1:2:5].end"#, r#"5"#, r#""#),
    (r#"[1:3].x"#, r#"undef"#, r#""#),
    (r#"[1,2].begin"#, r#"undef"#, r#""#),
    (r#""abc".x"#, r#"undef"#, r#""#),
    (r#"true && 1"#, r#"true"#, r#""#),
    (r#"0 || """#, r#"false"#, r#""#),
    (r#"abs(-3)"#, r#"3"#, r#""#),
    (r#"abs(-1/0)"#, r#"inf"#, r#""#),
    (r#"abs("a")"#, r#"undef"#, r#"WARNING: abs() parameter could not be converted"#),
    (r#"abs()"#, r#"undef"#, r#"WARNING: abs() number of parameters does not match"#),
    (r#"abs(1,2)"#, r#"undef"#, r#"WARNING: abs() number of parameters does not match"#),
    (r#"sign(-2)"#, r#"-1"#, r#""#),
    (r#"sign(0)"#, r#"0"#, r#""#),
    (r#"sign(3)"#, r#"1"#, r#""#),
    (r#"sign(-1/0)"#, r#"-1"#, r#""#),
    (r#"sign(0/0)"#, r#"0"#, r#""#),
    (r#"sign("a")"#, r#"undef"#, r#"WARNING: sign() parameter could not be converted"#),
    (r#"sin(30)"#, r#"0.5"#, r#""#),
    (r#"sin(45)"#, r#"0.707107"#, r#""#),
    (r#"sin(60)"#, r#"0.866025"#, r#""#),
    (r#"sin(90)"#, r#"1"#, r#""#),
    (r#"sin(180)"#, r#"0"#, r#""#),
    (r#"sin(-30)"#, r#"-0.5"#, r#""#),
    (r#"sin(210)"#, r#"-0.5"#, r#""#),
    (r#"sin(750)"#, r#"0.5"#, r#""#),
    (r#"sin(1e-10)"#, r#"1.74533e-12"#, r#""#),
    (r#"sin(1e300)"#, r#"nan"#, r#""#),
    (r#"sin(1/0)"#, r#"nan"#, r#""#),
    (r#"sin(0/0)"#, r#"nan"#, r#""#),
    (r#"sin(x=30)"#, r#"0.5"#, r#""#),
    (r#"sin()"#, r#"undef"#, r#"WARNING: sin() number of parameters does not match"#),
    (r#"sin("a")"#, r#"undef"#, r#"WARNING: sin() parameter could not be converted"#),
    (r#"cos(60)"#, r#"0.5"#, r#""#),
    (r#"cos(90)"#, r#"0"#, r#""#),
    (r#"cos(120)"#, r#"-0.5"#, r#""#),
    (r#"cos(-60)"#, r#"0.5"#, r#""#),
    (r#"cos(240)"#, r#"-0.5"#, r#""#),
    (r#"cos(30)"#, r#"0.866025"#, r#""#),
    (r#"cos(359.9999)"#, r#"1"#, r#""#),
    (r#"cos(1e300)"#, r#"nan"#, r#""#),
    (r#"tan(45)"#, r#"1"#, r#""#),
    (r#"tan(90)"#, r#"inf"#, r#""#),
    (r#"tan(-90)"#, r#"-inf"#, r#""#),
    (r#"tan(270)"#, r#"-inf"#, r#""#),
    (r#"tan(180)"#, r#"0"#, r#""#),
    (r#"tan(30)"#, r#"0.57735"#, r#""#),
    (r#"tan(60)"#, r#"1.73205"#, r#""#),
    (r#"tan(135)"#, r#"-1"#, r#""#),
    (r#"tan(-45)"#, r#"-1"#, r#""#),
    (r#"tan(1e17)"#, r#"-4.30594"#, r#""#),
    (r#"tan(1e300)"#, r#"nan"#, r#""#),
    (r#"asin(0.5)"#, r#"30"#, r#""#),
    (r#"asin(1)"#, r#"90"#, r#""#),
    (r#"asin(0.3)"#, r#"17.4576"#, r#""#),
    (r#"asin(2)"#, r#"nan"#, r#""#),
    (r#"acos(0.5)"#, r#"60"#, r#""#),
    (r#"acos(-1)"#, r#"180"#, r#""#),
    (r#"acos(0)"#, r#"90"#, r#""#),
    (r#"acos(2)"#, r#"nan"#, r#""#),
    (r#"atan(1)"#, r#"45"#, r#""#),
    (r#"atan(-1)"#, r#"-45"#, r#""#),
    (r#"atan(0.5)"#, r#"26.5651"#, r#""#),
    (r#"atan(1/0)"#, r#"90"#, r#""#),
    (r#"atan2(1,1)"#, r#"45"#, r#""#),
    (r#"atan2(1,0)"#, r#"90"#, r#""#),
    (r#"atan2(0,-1)"#, r#"180"#, r#""#),
    (r#"atan2(-0,-1)"#, r#"-180"#, r#""#),
    (r#"atan2(-1,-1)"#, r#"-135"#, r#""#),
    (r#"atan2(0,0)"#, r#"0"#, r#""#),
    (r#"atan2(1,"a")"#, r#"undef"#, r#"WARNING: atan2() parameter could not be converted"#),
    (r#"atan2(1)"#, r#"undef"#, r#"WARNING: atan2() number of parameters does not match"#),
    (r#"round(-2.5)"#, r#"-3"#, r#""#),
    (r#"round(2.5)"#, r#"3"#, r#""#),
    (r#"round(0.49999999999999994)"#, r#"0"#, r#""#),
    (r#"round(1/0)"#, r#"inf"#, r#""#),
    (r#"round("a")"#, r#"undef"#, r#"WARNING: round() parameter could not be converted"#),
    (r#"ceil(1.2)"#, r#"2"#, r#""#),
    (r#"ceil(-1.2)"#, r#"-1"#, r#""#),
    (r#"floor(-1.2)"#, r#"-2"#, r#""#),
    (r#"floor(0/0)"#, r#"nan"#, r#""#),
    (r#"pow(2,0.5)"#, r#"1.41421"#, r#""#),
    (r#"pow(2,1024)"#, r#"inf"#, r#""#),
    (r#"pow(-8,1/3)"#, r#"nan"#, r#""#),
    (r#"pow(2)"#, r#"undef"#, r#"WARNING: pow() number of parameters does not match"#),
    (r#"pow(2,"a")"#, r#"undef"#, r#"WARNING: pow() parameter could not be converted"#),
    (r#"sqrt(16)"#, r#"4"#, r#""#),
    (r#"sqrt(-1)"#, r#"nan"#, r#""#),
    (r#"exp(1)"#, r#"2.71828"#, r#""#),
    (r#"exp(1000)"#, r#"inf"#, r#""#),
    (r#"ln(10)"#, r#"2.30259"#, r#""#),
    (r#"ln(0)"#, r#"-inf"#, r#""#),
    (r#"log(100)"#, r#"2"#, r#""#),
    (r#"log(2,8)"#, r#"3"#, r#""#),
    (r#"log(1000)"#, r#"3"#, r#""#),
    (r#"log(2,"a")"#, r#"undef"#, r#"WARNING: log() parameter could not be converted"#),
    (r#"log("a")"#, r#"undef"#, r#"WARNING: log() parameter could not be converted"#),
    (r#"log(1,2,3)"#, r#"undef"#, r#"WARNING: log() number of parameters does not match"#),
    (r#"log()"#, r#"undef"#, r#"WARNING: log() number of parameters does not match"#),
    (r#"min(3,1,2)"#, r#"1"#, r#""#),
    (r#"min([3,1,2])"#, r#"1"#, r#""#),
    (r#"min([])"#, r#"undef"#, r#"WARNING: min() parameter could not be converted"#),
    (r#"min()"#, r#"undef"#, r#"WARNING: min() number of parameters does not match"#),
    (r#"min(1,"a")"#, r#"undef"#, r#"WARNING: min() parameter could not be converted"#),
    (r#"min("a",1)"#, r#"undef"#, r#"WARNING: min() parameter could not be converted"#),
    (r#"min(["b","a"])"#, r#""a""#, r#""#),
    (r#"min([[2],[1,5]])"#, r#"[1, 5]"#, r#""#),
    (r#"min([1,"a"])"#, r#"1"#, r#""#),
    (r#"min(["a",1])"#, r#""a""#, r#""#),
    (r#"min([3])"#, r#"3"#, r#""#),
    (r#"min(1)"#, r#"1"#, r#""#),
    (r#"min([1],[2])"#, r#"undef"#, r#"WARNING: min() parameter could not be converted"#),
    (r#"min(true)"#, r#"undef"#, r#"WARNING: min() parameter could not be converted"#),
    (r#"min([0/0,1])"#, r#"nan"#, r#""#),
    (r#"max([1,5,3])"#, r#"5"#, r#""#),
    (r#"max(4,9,2)"#, r#"9"#, r#""#),
    (r#"max(1,0/0)"#, r#"1"#, r#""#),
    (r#"max(0/0,1)"#, r#"nan"#, r#""#),
    (r#"max([1,0/0])"#, r#"1"#, r#""#),
    (r#"max([true,false])"#, r#"true"#, r#""#),
    (r#"max(["a","c","b"])"#, r#""c""#, r#""#),
    (r#"max(undef)"#, r#"undef"#, r#"WARNING: max() parameter could not be converted"#),
    (r#"max(a=1,b=5)"#, r#"5"#, r#""#),
    (r#"len([1,2,3])"#, r#"3"#, r#""#),
    (r#"len([])"#, r#"0"#, r#""#),
    (r#"len("héllo")"#, r#"5"#, r#""#),
    (r#"len("")"#, r#"0"#, r#""#),
    (r#"len(5)"#, r#"undef"#, r#"WARNING: len() parameter could not be converted"#),
    (r#"len()"#, r#"undef"#, r#"WARNING: len() number of parameters does not match"#),
    (r#"len([1:3])"#, r#"undef"#, r#"WARNING: len() parameter could not be converted"#),
    (r#"str(1,"a",[1,"b"],undef,true)"#, r#""1a[1, "b"]undeftrue""#, r#""#),
    (r#"str()"#, r#""""#, r#""#),
    (r#"str(1/3)"#, r#""0.333333""#, r#""#),
    (r#"str(1e6, 123456.7, 1e-6)"#, r#""1e+61234571e-6""#, r#""#),
    (r#"str([1:2:5])"#, r#""[1 : 2 : 5]""#, r#""#),
    (r#"str("a", ["b", ["c"]])"#, r#""a["b", ["c"]]""#, r#""#),
    (r#"chr(65)"#, r#""A""#, r#""#),
    (r#"chr(65,66)"#, r#""AB""#, r#""#),
    (r#"chr([72,105])"#, r#""Hi""#, r#""#),
    (r#"chr([65:67])"#, r#""ABC""#, r#""#),
    (r#"chr(65,[66,[67,[68]]],"x",[69:70])"#, r#""ABCDEF""#, r#""#),
    (r#"chr(0)"#, r#""""#, r#""#),
    (r#"chr(-1)"#, r#""""#, r#""#),
    (r#"chr(1114112)"#, r#""""#, r#""#),
    (r#"chr(55296)"#, r#""""#, r#""#),
    (r#"chr(65.7)"#, r#""A""#, r#""#),
    (r#"chr(4294967361)"#, r#""A""#, r#""#),
    (r#"chr(1e10)"#, r#""""#, r#""#),
    (r#"chr(0/0)"#, r#""""#, r#""#),
    (r#"chr("a")"#, r#""""#, r#""#),
    (r#"chr(undef)"#, r#""""#, r#""#),
    (r#"chr(8364)"#, r#""€""#, r#""#),
    (r#"chr(128512)"#, r#""😀""#, r#""#),
    (r#"chr([0:20000])"#, r#""""#, r#"WARNING: Bad range parameter in for statement: too many elements (20001)."#),
    (r#"ord("A")"#, r#"65"#, r#""#),
    (r#"ord("€")"#, r#"8364"#, r#""#),
    (r#"ord("😀x")"#, r#"128512"#, r#""#),
    (r#"ord("")"#, r#"undef"#, r#""#),
    (r#"ord("ab")"#, r#"97"#, r#""#),
    (r#"ord(5)"#, r#"undef"#, r#"WARNING: ord() argument 5 is not of type string"#),
    (r#"ord("a","b")"#, r#"undef"#, r#"WARNING: ord() called with 2 arguments, only 1 argument expected"#),
    (r#"ord()"#, r#"undef"#, r#""#),
    (r#"ord(undef)"#, r#"undef"#, r#"WARNING: ord() argument undef is not of type string"#),
    (r#"ord([1])"#, r#"undef"#, r#"WARNING: ord() argument [1] is not of type string"#),
    (r#"concat([1,2],[3])"#, r#"[1, 2, 3]"#, r#""#),
    (r#"concat(1,[2,[3]],"ab")"#, r#"[1, 2, [3], "ab"]"#, r#""#),
    (r#"concat()"#, r#"[]"#, r#""#),
    (r#"concat([],[])"#, r#"[]"#, r#""#),
    (r#"concat(undef)"#, r#"[undef]"#, r#""#),
    (r#"concat([1:3])"#, r#"[[1 : 1 : 3]]"#, r#""#),
    (r#"lookup(5,[[1,10],[2,20]])"#, r#"20"#, r#""#),
    (r#"lookup(1.5,[[1,10],[2,20]])"#, r#"15"#, r#""#),
    (r#"lookup(0,[[1,10],[2,20]])"#, r#"10"#, r#""#),
    (r#"lookup(1.5,[[2,20],[1,10]])"#, r#"15"#, r#""#),
    (r#"lookup(3,[[1,10],[2,20],[3,30],[2.5,100]])"#, r#"30"#, r#""#),
    (r#"lookup(2,[[1,10],[3,"x"],[4,40]])"#, r#"20"#, r#""#),
    (r#"lookup(1,[[1,10]])"#, r#"10"#, r#""#),
    (r#"lookup(1,[])"#, r#"undef"#, r#""#),
    (r#"lookup(1,5)"#, r#"undef"#, r#""#),
    (r#"lookup(1,[[1,"a"]])"#, r#"undef"#, r#""#),
    (r#"lookup(1.5,[[1,10,5],[2,20]])"#, r#"undef"#, r#""#),
    (r#"lookup("a",[[1,10]])"#, r#"undef"#, r#"WARNING: lookup("a", ...) first argument is not a number"#),
    (r#"lookup(1/0,[[1,2]])"#, r#"undef"#, r#"WARNING: lookup(inf, ...) first argument is not a number"#),
    (r#"lookup(0/0,[[1,2]])"#, r#"undef"#, r#"WARNING: lookup(nan, ...) first argument is not a number"#),
    (r#"lookup(1)"#, r#"undef"#, r#"WARNING: lookup() number of parameters does not match"#),
    (r#"search("a","abcdabcd")"#, r#"[0]"#, r#""#),
    (r#"search("a","abcdabcd",0)"#, r#"[[0, 4]]"#, r#""#),
    (r#"search("a","abcdabcd",1)"#, r#"[0]"#, r#""#),
    (r#"search("e","abcdabcd",1)"#, r#"[]"#, r#""#),
    (r#"search("e","abcdabcd")"#, r#"[]"#, r#""#),
    (r#"search("e","abcdabcd",0)"#, r#"[[]]"#, r#""#),
    (r#"search("ab","abcdabcd",0)"#, r#"[[0, 4], [1, 5]]"#, r#""#),
    (r#"search("ab","abcdabcd",2)"#, r#"[[0, 4], [1, 5]]"#, r#""#),
    (r#"search("aaa","aaaa",2)"#, r#"[[0, 1], [0, 1], [0, 1]]"#, r#""#),
    (r#"search("","abc")"#, r#"[]"#, r#""#),
    (r#"search("a","")"#, r#"[]"#, r#""#),
    (r#"search("🂡aЛ","a🂡Л🂡a🂡Л🂡a",0)"#, r#"[[1, 3, 5, 7], [0, 4, 8], [2, 6]]"#, r#""#),
    (r#"search("é","aé")"#, r#"[1]"#, r#""#),
    (r#"search("a",[["a",1],["b",2],["c",3],["d",4],["a",5],["b",6],["c",7],["d",8],["e",9]])"#, r#"[0]"#, r#""#),
    (r#"search("a",[["a",1],["b",2],["c",3],["d",4],["a",5],["b",6],["c",7],["d",8],["e",9]],0)"#, r#"[[0, 4]]"#, r#""#),
    (r#"search(3,[["a",1],["b",2],["c",3],["d",4],["a",5],["b",6],["c",7],["d",8],["e",3]],0,1)"#, r#"[2, 8]"#, r#""#),
    (r#"search("abc",[["a",1],["b",2],["c",3],["d",4],["a",5],["b",6],["c",7],["d",8],["e",9]],0)"#, r#"[[0, 4], [1, 5], [2, 6]]"#, r#""#),
    (r#"search("abc",[["a",1],["b",2],["c",3],["d",4],["a",5],["b",6],["c",7],["d",8],["e",9]],1)"#, r#"[0, 1, 2]"#, r#""#),
    (r#"search("abce",[["a",1],["b",2],["c",3],["d",4],["a",5],["b",6],["c",7],["d",8],["e",9]],2)"#, r#"[[0, 4], [1, 5], [2, 6], [8]]"#, r#""#),
    (r#"search("x",[["a",1],["b",2]])"#, r#"[]"#, r#"WARNING: search term not found: "x""#),
    (r#"search("x",[["a",1],["b",2]],0)"#, r#"[[]]"#, r#"WARNING: search term not found: "x""#),
    (r#"search("xa",[["a",1],["b",2]],0)"#, r#"[[], [0]]"#, r#"WARNING: search term not found: "x""#),
    (r#"search("a",[["a",1],"b"])"#, r#"[0]"#, r#""#),
    (r#"search("a",[["a",1],["b",2]],1,1)"#, r#"[]"#, r#"WARNING: search term not found: "a""#),
    (r#"search("a",[["a",1],["b",2]],1,2)"#, r#"[]"#, r#"WARNING: Invalid entry in search vector at index 0, required number of values in the entry: 3. Invalid entry: ["a", 1]"#),
    (r#"search("a",["abc","b","a"])"#, r#"[]"#, r#"WARNING: Invalid entry in search vector at index 0, required number of values in the entry: 1. Invalid entry: "abc""#),
    (r#"search("a",[1,"a"])"#, r#"[]"#, r#"WARNING: Invalid entry in search vector at index 0, required number of values in the entry: 1. Invalid entry: 1"#),
    (r#"search("b",["a",["b"]])"#, r#"[]"#, r#"WARNING: Invalid entry in search vector at index 0, required number of values in the entry: 1. Invalid entry: "a""#),
    (r#"search("1",[[10]])"#, r#"[0]"#, r#""#),
    (r#"search("[",[[["b"]]])"#, r#"[0]"#, r#""#),
    (r#"search("u",[[undef]])"#, r#"[0]"#, r#""#),
    (r#"search("a",[[""]])"#, r#"[]"#, r#"WARNING: search term not found: "a""#),
    (r#"search("a",5)"#, r#"[]"#, r#"WARNING: search term not found: "a""#),
    (r#"search("a","abc",-1)"#, r#"[[0]]"#, r#""#),
    (r#"search("a","aaa",1.9)"#, r#"[0]"#, r#""#),
    (r#"search("a",[["a",1]],"x")"#, r#"[[0]]"#, r#""#),
    (r#"search(1,[1,2,1,3])"#, r#"[0]"#, r#""#),
    (r#"search(1,[1,2,1,3],0)"#, r#"[0, 2]"#, r#""#),
    (r#"search(1,[1,2,1,3],2)"#, r#"[0, 2]"#, r#""#),
    (r#"search(5,[1,2])"#, r#"[]"#, r#""#),
    (r#"search(2,[[1,2],[2,3]],0,1)"#, r#"[0]"#, r#""#),
    (r#"search(2,[[1,2],[2,3]])"#, r#"[1]"#, r#""#),
    (r#"search(1,[[1,2]],1,5)"#, r#"[]"#, r#""#),
    (r#"search(1,[[2,1]],1,1)"#, r#"[0]"#, r#""#),
    (r#"search(2,[[2,1]],1,0)"#, r#"[0]"#, r#""#),
    (r#"search(1,"abc")"#, r#"[]"#, r#""#),
    (r#"search(1,5)"#, r#"[]"#, r#""#),
    (r#"search([1,2],[1,2,3,2])"#, r#"[0, 1]"#, r#""#),
    (r#"search([1,2],[1,2,3,2],0)"#, r#"[[0], [1, 3]]"#, r#""#),
    (r#"search([1,5],[1,2,3])"#, r#"[0, []]"#, r#""#),
    (r#"search([1,5],[1,2,3],0)"#, r#"[[0], []]"#, r#""#),
    (r#"search([1,5],[1,2,3],2)"#, r#"[[0], []]"#, r#""#),
    (r#"search(["a","b"],[["a",1],["b",2],["a",3]])"#, r#"[0, 1]"#, r#""#),
    (r#"search(["a","b"],[["a",1],["b",2],["a",3]],0)"#, r#"[[0, 2], [1]]"#, r#""#),
    (r#"search([[1,2]],[[1,2],[3,4]])"#, r#"[0]"#, r#""#),
    (r#"search([[1,2]],[[1,2],[3,4]],0)"#, r#"[[0]]"#, r#""#),
    (r#"search([3],[[1,2],[3,4]],1,0)"#, r#"[1]"#, r#""#),
    (r#"search([4],[[1,2],[3,4]],1,1)"#, r#"[1]"#, r#""#),
    (r#"search([1],[[1,2]],1,5)"#, r#"[[]]"#, r#""#),
    (r#"search([1,2],[[1],[2]])"#, r#"[0, 1]"#, r#""#),
    (r#"search([],[1,2])"#, r#"[]"#, r#""#),
    (r#"search(true,[true])"#, r#"undef"#, r#""#),
    (r#"search(undef,[undef])"#, r#"undef"#, r#""#),
    (r#"search("a")"#, r#"undef"#, r#"WARNING: search() number of parameters does not match"#),
    (r#"version()"#, r#"[2021, 1, 0]"#, r#""#),
    (r#"version(1)"#, r#"[2021, 1, 0]"#, r#""#),
    (r#"version_num()"#, r#"2.02101e+7"#, r#""#),
    (r#"version_num([2019,5])"#, r#"2.01905e+7"#, r#""#),
    (r#"version_num([2021,1,0])"#, r#"2.02101e+7"#, r#""#),
    (r#"version_num([1,2,3,4])"#, r#"undef"#, r#""#),
    (r#"version_num([2021,"a",0])"#, r#"undef"#, r#""#),
    (r#"version_num("a")"#, r#"undef"#, r#""#),
    (r#"version_num(1)"#, r#"undef"#, r#""#),
    (r#"norm([3,4])"#, r#"5"#, r#""#),
    (r#"norm([1,2,2])"#, r#"3"#, r#""#),
    (r#"norm([])"#, r#"0"#, r#""#),
    (r#"norm([1,"a"])"#, r#"undef"#, r#"WARNING: Incorrect arguments to norm()"#),
    (r#"norm(5)"#, r#"undef"#, r#""#),
    (r#"norm()"#, r#"undef"#, r#"WARNING: norm() number of parameters does not match"#),
    (r#"norm([1,2],[3])"#, r#"undef"#, r#"WARNING: norm() number of parameters does not match"#),
    (r#"cross([1,0,0],[0,1,0])"#, r#"[0, 0, 1]"#, r#""#),
    (r#"cross([1,2,3],[4,5,6])"#, r#"[-3, 6, -3]"#, r#""#),
    (r#"cross([1,2],[3,4])"#, r#"-2"#, r#""#),
    (r#"cross(["a",2],[3,4])"#, r#"-6"#, r#""#),
    (r#"cross([1,2,3],[4,5])"#, r#"undef"#, r#"WARNING: Invalid vector size of parameter for cross()"#),
    (r#"cross([1,"a",3],[4,5,6])"#, r#"undef"#, r#"WARNING: Invalid value in parameter vector for cross()"#),
    (r#"cross([1,0/0,3],[4,5,6])"#, r#"undef"#, r#"WARNING: Invalid value (NaN) in parameter vector for cross()"#),
    (r#"cross([1,1/0,3],[4,5,6])"#, r#"undef"#, r#"WARNING: Invalid value (INF) in parameter vector for cross()"#),
    (r#"cross(1,[1])"#, r#"undef"#, r#"WARNING: Invalid type of parameters for cross()"#),
    (r#"cross([1,2,3])"#, r#"undef"#, r#"WARNING: Invalid number of parameters for cross()"#),
    (r#"is_undef(undef)"#, r#"true"#, r#""#),
    (r#"is_undef(1)"#, r#"false"#, r#""#),
    (r#"is_undef()"#, r#"undef"#, r#"WARNING: is_undef() number of parameters does not match"#),
    (r#"is_undef(1,2)"#, r#"undef"#, r#"WARNING: is_undef() number of parameters does not match"#),
    (r#"is_list([])"#, r#"true"#, r#""#),
    (r#"is_list("a")"#, r#"false"#, r#""#),
    (r#"is_list([1:2])"#, r#"false"#, r#""#),
    (r#"is_list()"#, r#"undef"#, r#"WARNING: is_list() number of parameters does not match"#),
    (r#"is_num(1)"#, r#"true"#, r#""#),
    (r#"is_num(0/0)"#, r#"false"#, r#""#),
    (r#"is_num(1/0)"#, r#"true"#, r#""#),
    (r#"is_num("1")"#, r#"false"#, r#""#),
    (r#"is_num()"#, r#"undef"#, r#"WARNING: is_num() number of parameters does not match"#),
    (r#"is_bool(false)"#, r#"true"#, r#""#),
    (r#"is_bool(0)"#, r#"false"#, r#""#),
    (r#"is_bool()"#, r#"undef"#, r#"WARNING: is_bool() number of parameters does not match"#),
    (r#"is_string("")"#, r#"true"#, r#""#),
    (r#"is_string(1)"#, r#"false"#, r#""#),
    (r#"is_string()"#, r#"undef"#, r#"WARNING: is_string() number of parameters does not match"#),
    (r#"is_function(function(x) x)"#, r#"true"#, r#""#),
    (r#"is_function(1)"#, r#"false"#, r#""#),
    (r#"is_function()"#, r#"undef"#, r#"WARNING: is_function() number of parameters does not match"#),
    (r#"rands(0,1,2,42)"#, r#"[0.796543, 0.183435]"#, r#""#),
    (r#"rands(min=0,max=1,num_results=2,seed=42)"#, r#"[0.796543, 0.183435]"#, r#""#),
    (r#"rands(0,1,3,0)"#, r#"[0.592845, 0.844266, 0.857946]"#, r#""#),
    (r#"rands(5,10,4,7)"#, r#"[6.1367, 6.59486, 9.89111, 7.27792]"#, r#""#),
    (r#"rands(10,5,4,7)"#, r#"[6.1367, 6.59486, 9.89111, 7.27792]"#, r#""#),
    (r#"rands(0,1,2,1.5)"#, r#"[0.7768, 0.0249309]"#, r#""#),
    (r#"rands(0,1,2,-1)"#, r#"[0.111607, 0.562693]"#, r#""#),
    (r#"rands(-100,100,3,123456789)"#, r#"[98.1298, -97.3691, 44.7731]"#, r#""#),
    (r#"rands(0,1,2,1e20)"#, r#"[0.263902, 0.6545]"#, r#""#),
    (r#"rands(0,1,2,1/0)"#, r#"[0.0776717, 0.997662]"#, r#""#),
    (r#"rands(0,1,2,-1/0)"#, r#"[0.458262, 0.925352]"#, r#""#),
    (r#"rands(0,1,2,0/0)"#, r#"[0.592845, 0.844266]"#, r#""#),
    (r#"rands(0,1,2,0.1)"#, r#"[0.855521, 0.678363]"#, r#""#),
    (r#"rands(0,1,2,-0.1)"#, r#"[0.00170276, 0.360636]"#, r#""#),
    (r#"rands(0,1,2,1e-300)"#, r#"[0.238691, 0.371707]"#, r#""#),
    (r#"rands(0,1,-2,42)"#, r#"[0.796543, 0.183435]"#, r#""#),
    (r#"rands(0,1,2.5,42)"#, r#"[0.796543, 0.183435]"#, r#""#),
    (r#"rands(0,1,0,42)"#, r#"[]"#, r#""#),
    (r#"rands(3,3,2,42)"#, r#"[3, 3]"#, r#""#),
    (r#"rands(-1/0,1,1,42)"#, r#"[-1.82877e+307]"#, "WARNING: rands() range min cannot be infinite\nWARNING: resetting to -89884656743115785407263711865852178399035283762922498299458738401578630390014269380294779316383439085770229476757191232117160663444732091384233773351768758493024955288275641038122745045194664472037934254227566971152291618451611474082904279666061674137398913102072361584369088590459649940625202013092062429184.000000"),
    (r#"rands(0,1/0,1,42)"#, r#"[7.1597e+307]"#, "WARNING: rands() range max cannot be infinite\nWARNING: resetting to 89884656743115785407263711865852178399035283762922498299458738401578630390014269380294779316383439085770229476757191232117160663444732091384233773351768758493024955288275641038122745045194664472037934254227566971152291618451611474082904279666061674137398913102072361584369088590459649940625202013092062429184.000000"),
    (r#"rands(0,1,1/0,42)"#, r#"[0.796543]"#, "WARNING: rands() cannot create an infinite number of results\nWARNING: resetting number of results to 1"),
    (r#"rands("a",1,1)"#, r#"undef"#, r#""#),
    (r#"rands(0,1)"#, r#"undef"#, r#"WARNING: rands() number of parameters does not match"#),
    (r#"rands(0,1,"2",42)"#, r#"undef"#, r#""#),
    (r#"rands(0,1,2,"s")"#, r#"undef"#, r#""#),
    (r#"[1,2,3][[0]]"#, r#"undef"#, r#""#),
    (r#"[1,2,3][2.9999999]"#, r#"3"#, r#""#),
    (r#""abc"[-0.5]"#, r#""a""#, r#""#),
    (r#""é" > "z""#, r#"true"#, r#""#),
    (r#""Z" < "a""#, r#"true"#, r#""#),
    (r#"true <= false"#, r#"false"#, r#""#),
    (r#"1 < undef"#, r#"undef"#, r#"WARNING: undefined operation (number < undefined)"#),
    (r#"undef - undef"#, r#"undef"#, r#"WARNING: undefined operation (undefined - undefined)"#),
    (r#"undef * undef"#, r#"undef"#, r#"WARNING: undefined operation (undefined * undefined)"#),
    (r#""a" == ["a"]"#, r#"false"#, r#""#),
    (r#"[] * [1]"#, r#"undef"#, r#"WARNING: Multiplication is undefined on empty vectors"#),
    (r#"[[1,2]] * [1,2]"#, r#"[5]"#, r#""#),
    (r#"[[1,2]] * [[3],[4]]"#, r#"[[11]]"#, r#""#),
    (r#"[0:2:5] == [0:2:4]"#, r#"true"#, r#""#),
    (r#"[0:2:5] == [0:3:5]"#, r#"false"#, r#""#),
    (r#"[1:2:5][2.5]"#, r#"5"#, r#""#),
    (r#"5 % (1/0)"#, r#"5"#, r#""#),
    (r#"(1/0) % 2"#, r#"nan"#, r#""#),
    (r#"-5 % -3"#, r#"-2"#, r#""#),
    (r#"max("a","b")"#, r#"undef"#, r#"WARNING: max() parameter could not be converted"#),
    (r#"min([undef,1])"#, r#"undef"#, r#""#),
    (r#"max([1,undef])"#, r#"1"#, r#""#),
    (r#"max([[1,2],[1,"a"]])"#, r#"[1, 2]"#, r#""#),
    (r#"concat("ab","cd")"#, r#"["ab", "cd"]"#, r#""#),
    (r#"concat([[1]],[[2]])"#, r#"[[1], [2]]"#, r#""#),
    (r#"norm([1/0,1])"#, r#"inf"#, r#""#),
    (r#"norm([[1]])"#, r#"undef"#, r#"WARNING: Incorrect arguments to norm()"#),
    (r#"cross([[1],2,3],[4,5,6])"#, r#"undef"#, r#"WARNING: Invalid value in parameter vector for cross()"#),
    (r#"cross([1,2],[3,4,5])"#, r#"undef"#, r#"WARNING: Invalid vector size of parameter for cross()"#),
    (r#"round(-0.5)"#, r#"-1"#, r#""#),
    (r#"round(-0.4)"#, r#"0"#, r#""#),
    (r#"sign(-0)"#, r#"0"#, r#""#),
    (r#"abs(-0)"#, r#"0"#, r#""#),
    (r#"exp(-1/0)"#, r#"0"#, r#""#),
    (r#"ln(-1)"#, r#"nan"#, r#""#),
    (r#"sqrt(1/0)"#, r#"inf"#, r#""#),
    (r#"atan2(1/0,1/0)"#, r#"45"#, r#""#),
    (r#"asin(-0.5)"#, r#"-30"#, r#""#),
    (r#"acos(-0.5)"#, r#"120"#, r#""#),
    (r#"acos(0.8660254037844386)"#, r#"30"#, r#""#),
    (r#"asin(0.7071067811865476)"#, r#"45"#, r#""#),
    (r#"atan(1.7320508075688772)"#, r#"60"#, r#""#),
    (r#"atan(0.5773502691896257)"#, r#"30"#, r#""#),
    (r#"sin(360)"#, r#"0"#, r#""#),
    (r#"cos(360)"#, r#"1"#, r#""#),
    (r#"sin(-360)"#, r#"0"#, r#""#),
    (r#"cos(-90)"#, r#"0"#, r#""#),
    (r#"sin(-0)"#, r#"0"#, r#""#),
    (r#"cos(180)"#, r#"-1"#, r#""#),
    (r#"cos(270)"#, r#"0"#, r#""#),
    (r#"sin(270)"#, r#"-1"#, r#""#),
    (r#"tan(0)"#, r#"0"#, r#""#),
    (r#"tan(-180)"#, r#"0"#, r#""#),
    (r#"tan(360)"#, r#"0"#, r#""#),
    (r#"tan(225)"#, r#"1"#, r#""#),
    (r#"tan(-135)"#, r#"1"#, r#""#),
    (r#"tan(1e16)"#, r#"-6.19958"#, r#""#),
    (r#"sin(1e18)"#, r#"-0.788011"#, r#""#),
    (r#"cos(1e18)"#, r#"-0.615661"#, r#""#),
    (r#"sin(1.5e18)"#, r#"-0.970296"#, r#""#),
    (r#"sin(-1.5e18)"#, r#"0"#, r#""#),
    (r#"sin(15)"#, r#"0.258819"#, r#""#),
    (r#"cos(75)"#, r#"0.258819"#, r#""#),
    (r#"sin(0.1)"#, r#"0.00174533"#, r#""#),
    (r#"ceil(-0.5)"#, r#"0"#, r#""#),
    (r#"floor(0.5)"#, r#"0"#, r#""#),
    (r#"pow(0,0)"#, r#"1"#, r#""#),
    (r#"pow(-2,3)"#, r#"-8"#, r#""#),
    (r#"pow(1/0,0)"#, r#"1"#, r#""#),
    (r#"log(0)"#, r#"-inf"#, r#""#),
    (r#"log(-1)"#, r#"nan"#, r#""#),
    (r#"log(1,1)"#, r#"nan"#, r#""#),
    (r#"log(10,1/0)"#, r#"inf"#, r#""#),
    (r#"ln(1/0)"#, r#"inf"#, r#""#),
    (r#"len([[1,2],[3]])"#, r#"2"#, r#""#),
    (r#"len(undef)"#, r#"undef"#, r#"WARNING: len() parameter could not be converted"#),
    (r#"len(true)"#, r#"undef"#, r#"WARNING: len() parameter could not be converted"#),
    (r#"str(0.1+0.2, -0, 1/0, -1/0, 0/0)"#, r#""0.30inf-infnan""#, r#""#),
    (r#"str(undef)"#, r#""undef""#, r#""#),
    (r#"chr(1114111)"#, r#""􏿿""#, r#""#),
    (r#"chr(127)"#, r#""""#, r#""#),
    (r#"chr(160)"#, r#"" ""#, r#""#),
    (r#"chr([])"#, r#""""#, r#""#),
    (r#"chr([[]])"#, r#""""#, r#""#),
    (r#"ord(chr(1114111))"#, r#"1.11411e+6"#, r#""#),
    (r#"ord(" ")"#, r#"32"#, r#""#),
    (r#"search("é",[["é",1]])"#, r#"[0]"#, r#""#),
    (r#"search(["a"],"abc")"#, r#"[[]]"#, r#""#),
    (r#"search("a",[[["a"]]])"#, r#"[]"#, r#"WARNING: search term not found: "a""#),
    (r#"search(1,[[1,2],[1]],0,1)"#, r#"[]"#, r#""#),
    (r#"search(1,[[3,1],[1]],0,1)"#, r#"[0]"#, r#""#),
    (r#"search([1,[2]],[1,[2],3],0)"#, r#"[[0], [1]]"#, r#""#),
    (r#"search("aa","a",0)"#, r#"[[0], [0]]"#, r#""#),
    (r#"search("ab","ba",1)"#, r#"[1, 0]"#, r#""#),
    (r#"search(["x"],[["x",1],["x",2]],2)"#, r#"[[0, 1]]"#, r#""#),
    (r#"search(["x","y"],[["x",1],["x",2]],1)"#, r#"[0, []]"#, r#""#),
    (r#"search(0/0,[0/0])"#, r#"[]"#, r#""#),
    (r#"search(1/0,[1/0,1])"#, r#"[0]"#, r#""#),
    (r#"search("b",[["a","b"]],0,1)"#, r#"[[0]]"#, r#""#),
    (r#"search("b",[["a","bc"]],0,1)"#, r#"[[0]]"#, r#""#),
    (r#"search("2",[["a",21]],0,1)"#, r#"[[0]]"#, r#""#),
    (r#"search(undef,[1])"#, r#"undef"#, r#""#),
    (r#"search([undef],[undef,1])"#, r#"[0]"#, r#""#),
    (r#"lookup(-5,[[-10,1],[0,2]])"#, r#"1.5"#, r#""#),
    (r#"lookup(0,[[-10,1],[0,2],[10,3]])"#, r#"2"#, r#""#),
    (r#"lookup(5,[[-10,1],[0,2],[10,3]])"#, r#"2.5"#, r#""#),
    (r#"lookup(100,[[-10,1],[0,2],[10,3]])"#, r#"3"#, r#""#),
    (r#"lookup(1,[[1,1/0],[2,3]])"#, r#"inf"#, r#""#),
    (r#"lookup(1.5,[[1,1/0],[2,3]])"#, r#"inf"#, r#""#),
    (r#"lookup(2,[[1,5],[2]])"#, r#"5"#, r#""#),
    (r#"lookup(2,[[1,5],[1,7]])"#, r#"5"#, r#""#),
    (r#"lookup(1,[[1,5],[1,7]])"#, r#"5"#, r#""#),
    (r#"lookup(0,[[1,5],[1,7]])"#, r#"5"#, r#""#),
    (r#"version_num([2021,1])"#, r#"2.02101e+7"#, r#""#),
    (r#"is_undef([])"#, r#"false"#, r#""#),
    (r#"is_list([[1]])"#, r#"true"#, r#""#),
    (r#"is_num(-1/0)"#, r#"true"#, r#""#),
    (r#"is_bool(undef)"#, r#"false"#, r#""#),
    (r#"is_string("a","b")"#, r#"undef"#, r#"WARNING: is_string() number of parameters does not match"#),
    (r#"is_function(undef)"#, r#"false"#, r#""#),
    (r#"rands(0,1,1,42)"#, r#"[0.796543]"#, r#""#),
    (r#"rands(0,1,1)"#, r#"[0.183435]"#, r#""#),
    (r#"rands(0,1,2,1e9)"#, r#"[0.419521, 0.72467]"#, r#""#),
    (r#"rands(0,1,2,4294967296)"#, r#"[0.185082, 0.931541]"#, r#""#),
    (r#"rands(0,1,2,2147483647)"#, r#"[0.592845, 0.844266]"#, r#""#),
    (r#"rands(0,1,2,2147483648)"#, r#"[0.997185, 0.932557]"#, r#""#),
    (r#"rands(0,1,2,-2147483648)"#, r#"[0.111607, 0.562693]"#, r#""#),
    (r#"rands(0,1,2,3.14159)"#, r#"[0.500608, 0.25165]"#, r#""#),
    (r#"rands(-5,-2,2,42)"#, r#"[-2.61037, -4.4497]"#, r#""#),
    (r#"rands(0,1e308,2,42)"#, r#"[7.96543e+307, 1.83435e+307]"#, r#""#),
    (r#"rands(0,1,1,-0)"#, r#"[0.592845]"#, r#""#),
    (r#"atan(1/sqrt(3)) - 30"#, r#"3.55271e-15"#, r#""#),
    (r#"tan(390) - 0.57735"#, r#"2.6919e-7"#, r#""#),
    (r#"tan(30) - 1/sqrt(3)"#, r#"-1.11022e-16"#, r#""#),
    (r#"sin(45) - sqrt(2)/2"#, r#"0"#, r#""#),
    (r#"cos(30) - sqrt(3)/2"#, r#"0"#, r#""#),
    (r#"asin(sqrt(3)/2)"#, r#"60"#, r#""#),
    (r#"acos(sqrt(2)/2)"#, r#"45"#, r#""#),
    (r#"sin(1) - 0.0174524"#, r#"6.43728e-9"#, r#""#),
    (r#"cos(89) - 0.0174524"#, r#"6.43728e-9"#, r#""#),
    (r#"atan2(1,sqrt(3))"#, r#"30"#, r#""#),
    (r#"atan2(sqrt(3),1) - 60"#, r#"0"#, r#""#),
    (r#"exp(1) - 2.71828"#, r#"1.82846e-6"#, r#""#),
    (r#"ln(2) - 0.693147"#, r#"1.8056e-7"#, r#""#),
    (r#"pow(2,0.5) - sqrt(2)"#, r#"0"#, r#""#),
    (r#"log(1000) - 3"#, r#"-4.44089e-16"#, r#""#),
    (r#"("a" + 1) + ("b" * 2)"#, r#"undef"#, "WARNING: undefined operation (string * number)\nWARNING: undefined operation (string + number)\nWARNING: undefined operation (undefined + undefined)"),
    (r#"(undef < 1) == ([1] < ["a"])"#, r#"true"#, "WARNING: undefined operation (number < string)\n\tin vector comparison at index 0\nWARNING: undefined operation (undefined < number)"),
];

/// Evaluates the expressions of the table, collecting warnings as OpenSCAD prints them.
#[derive(Default)]
struct Eval {
    warnings: Vec<String>,
}

impl Eval {
    fn check(&mut self, r: Result<Value, String>) -> Value {
        r.unwrap_or_else(|m| {
            self.warnings.push(m);
            Value::Undef
        })
    }

    fn expr(&mut self, e: &Expr) -> Value {
        match &e.kind {
            ExprKind::Undef => Value::Undef,
            ExprKind::Bool(b) => Value::Bool(*b),
            ExprKind::Number(n) => Value::Number(*n),
            ExprKind::String(s) => Value::string(s),
            ExprKind::Vector(elements) => Value::vector(
                elements
                    .iter()
                    .map(|el| match el {
                        Element::Expr(e) => self.expr(e),
                        Element::Comp(_) => panic!("no comprehensions in the table"),
                    })
                    .collect(),
            ),
            ExprKind::Range { start, step, end } => {
                let begin = self.expr(start).as_number();
                let step = step
                    .as_ref()
                    .map_or(Some(1.0), |s| self.expr(s).as_number());
                let end = self.expr(end).as_number();
                match (begin, step, end) {
                    (Some(begin), Some(step), Some(end)) => {
                        assert!(begin <= end, "no reversed ranges in the table");
                        Value::Range(Range { begin, step, end }.into())
                    }
                    _ => Value::Undef,
                }
            }
            ExprKind::Unary(op, a) => {
                let a = self.expr(a);
                let r = ops::unary(*op, &a);
                self.check(r)
            }
            ExprKind::Binary(BinOp::And, a, b) => {
                Value::Bool(self.expr(a).truthy() && self.expr(b).truthy())
            }
            ExprKind::Binary(BinOp::Or, a, b) => {
                Value::Bool(self.expr(a).truthy() || self.expr(b).truthy())
            }
            ExprKind::Binary(op, a, b) => {
                // 2021.01 evaluates the right operand first (its warnings come first).
                let b = self.expr(b);
                let a = self.expr(a);
                let r = ops::binary(*op, &a, &b);
                self.check(r)
            }
            ExprKind::Ternary(c, t, f) => {
                if self.expr(c).truthy() {
                    self.expr(t)
                } else {
                    self.expr(f)
                }
            }
            ExprKind::Index(v, i) => {
                let (v, i) = (self.expr(v), self.expr(i));
                let r = ops::index(&v, &i);
                self.check(r)
            }
            ExprKind::Member(v, name) => {
                let v = self.expr(v);
                let r = ops::member(&v, name);
                self.check(r)
            }
            ExprKind::Function(..) => Value::Function(Rc::new(Closure {
                id: 0,
                text: Rc::from("function"),
            })),
            ExprKind::Call(callee, args) => {
                let ExprKind::Var(name, _) = &callee.kind else {
                    panic!("only built-in calls in the table");
                };
                let args: Vec<Arg> = args
                    .iter()
                    .map(|a| Arg {
                        name: a.name.as_ref().map(|n| n.name.clone()),
                        value: self.expr(&a.value),
                    })
                    .collect();
                builtins::call(name, &args, &mut self.warnings)
                    .unwrap_or_else(|| panic!("{name} is not a built-in"))
            }
            other => panic!("not supported by the table's evaluator: {other:?}"),
        }
    }
}

/// The expression's value as `echo` prints it and its warnings as the table writes them.
fn evaluate(src: &str) -> (String, String) {
    let text = format!("x = {src};");
    let parsed = syntax::parse(&text, FileId(0)).unwrap_or_else(|e| panic!("{src}: {e:?}"));
    let StmtKind::Assign(a) = &parsed.ast.stmts[0].kind else {
        panic!("{src}: not an assignment");
    };
    let mut ev = Eval::default();
    let v = ev.expr(&a.value);
    let warnings: Vec<String> = ev
        .warnings
        .iter()
        .map(|w| format!("WARNING: {w}"))
        .collect();
    (v.repr(), warnings.join("\n"))
}

#[test]
fn table_matches_openscad_2021_01() {
    let mut failures = Vec::new();
    for &(src, echo, warnings) in TABLE {
        let got = evaluate(src);
        if got != (echo.to_string(), warnings.to_string()) {
            failures.push(format!(
                "{src}\n  expected: {echo} {warnings:?}\n  got:      {} {:?}",
                got.0, got.1
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} rows differ:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn table_covers_every_built_in() {
    assert!(TABLE.len() >= 150);
    let names = [
        "abs",
        "sign",
        "rands",
        "min",
        "max",
        "sin",
        "cos",
        "tan",
        "asin",
        "acos",
        "atan",
        "atan2",
        "round",
        "ceil",
        "floor",
        "pow",
        "sqrt",
        "exp",
        "ln",
        "log",
        "len",
        "str",
        "chr",
        "ord",
        "concat",
        "lookup",
        "search",
        "version",
        "version_num",
        "norm",
        "cross",
        "is_undef",
        "is_list",
        "is_num",
        "is_bool",
        "is_string",
        "is_function",
    ];
    for name in names {
        let call = format!("{name}(");
        let rows = TABLE.iter().filter(|r| r.0.starts_with(&call)).count();
        assert!(rows >= 2, "{name}: {rows} rows");
    }
}

/// Removes OpenSCAD's " in file F, line N" from the end of a line.
fn strip_location(line: &str) -> &str {
    if let Some(i) = line.rfind(" in file ")
        && let Some((_, n)) = line[i..].rsplit_once(", line ")
        && !n.is_empty()
        && n.bytes().all(|b| b.is_ascii_digit())
    {
        return &line[..i];
    }
    line
}

#[test]
fn oracle_agrees_with_the_table() {
    if !common::have_openscad() {
        common::oracle::say("SKIPPED: openscad not found (oracle_agrees_with_the_table)");
        return;
    }
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("builtins-oracle");
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let scad = dir.join("table.scad");
    let echo = dir.join("table.echo");
    let source: String = TABLE.iter().map(|r| format!("echo({});\n", r.0)).collect();
    std::fs::write(&scad, source).expect("write table.scad");
    let _ = std::fs::remove_file(&echo);
    let out = Command::new("openscad")
        .arg("-o")
        .arg(&echo)
        .arg(&scad)
        .output()
        .expect("openscad runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&echo).expect("openscad wrote the .echo file");
    let mut rows = Vec::new();
    let mut block: Vec<&str> = Vec::new();
    for line in text.lines() {
        if let Some(value) = line.strip_prefix("ECHO: ") {
            rows.push((value.to_string(), block.join("\n")));
            block.clear();
        } else if !line.is_empty() {
            block.push(strip_location(line));
        }
    }
    assert_eq!(rows.len(), TABLE.len(), "one ECHO line per row");
    let mut failures = Vec::new();
    for (&(src, echo, warnings), (o_echo, o_warnings)) in TABLE.iter().zip(&rows) {
        if (echo, warnings) != (o_echo.as_str(), o_warnings.as_str()) {
            failures.push(format!(
                "{src}\n  table:    {echo} {warnings:?}\n  openscad: {o_echo} {o_warnings:?}"
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} rows differ:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
