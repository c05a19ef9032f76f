"""The robot language of paper 4.1.3: tokenizer, parser (AST with source spans), evaluator."""
