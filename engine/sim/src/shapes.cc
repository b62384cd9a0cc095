// The object catalogue: each category as a few analytic primitives at its
// real size. Sizes are those of common kitchen items (metres):
//
//   coffee_mug     9.5 tall, 8.2 diameter, 4 mm wall, C-shaped handle
//   beer_bottle    23.2 tall (0.33 l longneck): 6.2 body, 2.5 neck; glass with a paper label
//   wooden_spoon   30 long: 1.4 handle, 7.6 x 4.8 bowl
//   soup_bowl      7 tall, 15 across the rim, 9 at the foot; filled with soup to 3.5
//   knife          26 long: 15 x 2.6 x 0.2 steel blade, 11 handle
//   lemon          8.4 x 5.6 x 5.6 ellipsoid with pointed ends
//   orange         7.6 sphere
//   grater         10 x 8 x 23 box grater with a handle loop on top
//   cheese         9 x 6 x 5 block
//   cutting_board  36 x 24 x 1.5
//   cup            10 tall, 6 at the foot, 8 at the rim (a tumbler)
//   plate          26 across, 2 tall, with a 1.2 deep well
#include <algorithm>
#include <array>
#include <cmath>

#include "anchoring/sim/scene.h"

namespace anchoring::sim {

namespace {

using Eigen::Vector3f;

Material Mat(float r, float g, float b, Texture texture, Surface surface) {
  return Material{Vector3f(r, g, b), texture, surface};
}

// Finishes a shape: bounds from the solids, footprint about the origin.
Shape Finish(Shape shape) {
  shape.UpdateBounds();
  float r = 0;
  for (float x : {shape.bounds.min().x(), shape.bounds.max().x()})
    for (float y : {shape.bounds.min().y(), shape.bounds.max().y()}) r = std::max(r, std::hypot(x, y));
  shape.footprint_radius = r;
  return shape;
}

Shape CoffeeMug() {
  Shape s;
  s.category = "coffee_mug";
  s.materials = {Mat(0.72f, 0.12f, 0.10f, Texture::kPlain, Surface::kGlossy)};
  s.primitives = {
      Primitive::Cylinder(Vector3f(0, 0, 0), 0.041f, 0.095f, 0),
      Primitive::Cylinder(Vector3f(0, 0, 0.008f), 0.037f, 0.095f, 0).Carving(),  // open top, 8 mm base
      Primitive::Capsule(Vector3f(0.039f, 0, 0.078f), Vector3f(0.066f, 0, 0.074f), 0.0055f, 0),
      Primitive::Capsule(Vector3f(0.066f, 0, 0.074f), Vector3f(0.066f, 0, 0.026f), 0.0055f, 0),
      Primitive::Capsule(Vector3f(0.066f, 0, 0.026f), Vector3f(0.039f, 0, 0.022f), 0.0055f, 0),
  };
  s.grip = Vector3f(0.066f, 0, 0.05f);
  return Finish(s);
}

Shape BeerBottle() {
  Shape s;
  s.category = "beer_bottle";
  s.materials = {Mat(0.36f, 0.19f, 0.06f, Texture::kPlain, Surface::kGlass),
                 Mat(0.92f, 0.88f, 0.74f, Texture::kLabel, Surface::kMatte),
                 Mat(0.80f, 0.68f, 0.30f, Texture::kPlain, Surface::kMetal)};
  s.primitives = {
      Primitive::Cylinder(Vector3f(0, 0, 0), 0.031f, 0.145f, 0),                // body (glass)
      Primitive::Cylinder(Vector3f(0, 0, 0.015f), 0.0314f, 0.055f, 1),          // label, low on the body
      Primitive::Frustum(Vector3f(0, 0, 0.145f), 0.031f, 0.0125f, 0.035f, 0),   // shoulder
      Primitive::Cylinder(Vector3f(0, 0, 0.18f), 0.0125f, 0.045f, 0),           // neck
      Primitive::Cylinder(Vector3f(0, 0, 0.225f), 0.0135f, 0.007f, 2),          // crown cap
  };
  s.grip = Vector3f(0, 0, 0.11f);
  return Finish(s);
}

Shape WoodenSpoon() {
  Shape s;
  s.category = "wooden_spoon";
  s.materials = {Mat(0.76f, 0.58f, 0.36f, Texture::kWoodGrain, Surface::kMatte)};
  s.primitives = {
      Primitive::Capsule(Vector3f(-0.143f, 0, 0.007f), Vector3f(0.08f, 0, 0.007f), 0.007f, 0),
      Primitive::Ellipsoid(Vector3f(0.112f, 0, 0.009f), Vector3f(0.038f, 0.024f, 0.009f), 0),
  };
  s.grip = Vector3f(-0.11f, 0, 0.007f);
  return Finish(s);
}

Shape SoupBowl() {
  Shape s;
  s.category = "soup_bowl";
  s.materials = {Mat(0.93f, 0.92f, 0.88f, Texture::kPlain, Surface::kGlossy),
                 Mat(0.82f, 0.40f, 0.14f, Texture::kPlain, Surface::kMatte)};
  // The inner wall has the outer wall's slope, (0.075 - 0.045) / 0.07 ≈ 0.43,
  // a little steeper (0.496) so that the rim is 4 mm and the foot 8 mm thick.
  s.primitives = {
      Primitive::Frustum(Vector3f(0, 0, 0), 0.045f, 0.075f, 0.07f, 0),
      Primitive::Frustum(Vector3f(0, 0, 0.008f), 0.040f, 0.0757f, 0.072f, 0).Carving(),
      Primitive::Frustum(Vector3f(0, 0, 0.008f), 0.0399f, 0.0533f, 0.027f, 1),  // soup up to 3.5 cm
  };
  s.grip = Vector3f(0.073f, 0, 0.065f);
  return Finish(s);
}

Shape Knife() {
  Shape s;
  s.category = "knife";
  s.materials = {Mat(0.78f, 0.80f, 0.82f, Texture::kPlain, Surface::kMetal),
                 Mat(0.12f, 0.10f, 0.09f, Texture::kPlain, Surface::kGlossy)};
  // Lying flat: blade along +x, its edge on the -y side.
  s.primitives = {
      Primitive::Box(Vector3f(0.055f, 0, 0.011f), Vector3f(0.075f, 0.013f, 0.001f), 0),
      Primitive::Capsule(Vector3f(-0.119f, 0, 0.011f), Vector3f(-0.025f, 0, 0.011f), 0.011f, 1),
  };
  s.grip = Vector3f(-0.07f, 0, 0.011f);
  return Finish(s);
}

Shape Lemon() {
  Shape s;
  s.category = "lemon";
  s.materials = {Mat(0.95f, 0.84f, 0.18f, Texture::kCitrusPeel, Surface::kGlossy)};
  s.primitives = {
      Primitive::Ellipsoid(Vector3f(0, 0, 0.028f), Vector3f(0.036f, 0.028f, 0.028f), 0),
      Primitive::Ellipsoid(Vector3f(0.035f, 0, 0.028f), Vector3f(0.007f, 0.0065f, 0.0065f), 0),
      Primitive::Ellipsoid(Vector3f(-0.035f, 0, 0.028f), Vector3f(0.007f, 0.0065f, 0.0065f), 0),
  };
  s.grip = Vector3f(0, 0, 0.056f);
  return Finish(s);
}

Shape Orange() {
  Shape s;
  s.category = "orange";
  s.materials = {Mat(0.96f, 0.52f, 0.08f, Texture::kCitrusPeel, Surface::kGlossy)};
  s.primitives = {Primitive::Ellipsoid(Vector3f(0, 0, 0.038f), Vector3f(0.038f, 0.038f, 0.038f), 0)};
  s.grip = Vector3f(0, 0, 0.076f);
  return Finish(s);
}

Shape Grater() {
  Shape s;
  s.category = "grater";
  s.materials = {Mat(0.74f, 0.75f, 0.77f, Texture::kGraterHoles, Surface::kMetal),
                 Mat(0.10f, 0.10f, 0.11f, Texture::kPlain, Surface::kGlossy)};
  // Standing: the wide grating faces look along ±y.
  s.primitives = {
      Primitive::Box(Vector3f(0, 0, 0.115f), Vector3f(0.05f, 0.04f, 0.115f), 0),
      Primitive::Capsule(Vector3f(-0.035f, 0, 0.232f), Vector3f(-0.035f, 0, 0.262f), 0.008f, 1),
      Primitive::Capsule(Vector3f(-0.035f, 0, 0.262f), Vector3f(0.035f, 0, 0.262f), 0.008f, 1),
      Primitive::Capsule(Vector3f(0.035f, 0, 0.262f), Vector3f(0.035f, 0, 0.232f), 0.008f, 1),
  };
  s.grip = Vector3f(0, 0, 0.262f);
  return Finish(s);
}

Shape Cheese() {
  Shape s;
  s.category = "cheese";
  s.materials = {Mat(0.98f, 0.80f, 0.34f, Texture::kCheese, Surface::kMatte)};
  s.primitives = {Primitive::Box(Vector3f(0, 0, 0.025f), Vector3f(0.045f, 0.03f, 0.025f), 0)};
  s.grip = Vector3f(0, 0, 0.05f);
  return Finish(s);
}

Shape CuttingBoard() {
  Shape s;
  s.category = "cutting_board";
  s.materials = {Mat(0.82f, 0.64f, 0.42f, Texture::kWoodGrain, Surface::kMatte)};
  s.primitives = {Primitive::Box(Vector3f(0, 0, 0.0075f), Vector3f(0.18f, 0.12f, 0.0075f), 0)};
  s.grip = Vector3f(0.17f, 0, 0.015f);
  return Finish(s);
}

Shape Cup() {
  Shape s;
  s.category = "cup";
  s.materials = {Mat(0.18f, 0.42f, 0.82f, Texture::kPlain, Surface::kGlossy)};
  s.primitives = {
      Primitive::Frustum(Vector3f(0, 0, 0), 0.030f, 0.040f, 0.10f, 0),
      Primitive::Frustum(Vector3f(0, 0, 0.006f), 0.028f, 0.038f, 0.10f, 0).Carving(),
  };
  s.grip = Vector3f(0.036f, 0, 0.06f);
  return Finish(s);
}

Shape Plate() {
  Shape s;
  s.category = "plate";
  s.materials = {Mat(0.95f, 0.95f, 0.93f, Texture::kPlain, Surface::kGlossy)};
  s.primitives = {
      Primitive::Cylinder(Vector3f(0, 0, 0), 0.13f, 0.02f, 0),
      Primitive::Frustum(Vector3f(0, 0, 0.008f), 0.085f, 0.115f, 0.02f, 0).Carving(),
  };
  s.grip = Vector3f(0.125f, 0, 0.02f);
  return Finish(s);
}

}  // namespace

const std::vector<std::string>& Categories() {
  static const std::vector<std::string> kCategories = {"coffee_mug", "beer_bottle", "wooden_spoon", "soup_bowl",
                                                       "knife",      "lemon",       "orange",       "grater",
                                                       "cheese",     "cutting_board", "cup",        "plate"};
  return kCategories;
}

Result<Shape> MakeShape(std::string_view category) {
  if (category == "coffee_mug") return CoffeeMug();
  if (category == "beer_bottle") return BeerBottle();
  if (category == "wooden_spoon") return WoodenSpoon();
  if (category == "soup_bowl") return SoupBowl();
  if (category == "knife") return Knife();
  if (category == "lemon") return Lemon();
  if (category == "orange") return Orange();
  if (category == "grater") return Grater();
  if (category == "cheese") return Cheese();
  if (category == "cutting_board") return CuttingBoard();
  if (category == "cup") return Cup();
  if (category == "plate") return Plate();
  return NotFoundError("no simulated object of category '" + std::string(category) + "'")
      .WithDetail("category", std::string(category));
}

}  // namespace anchoring::sim
