within;
package ShapingTests "Models used only by the input-shaping and sweep tests"
end ShapingTests;
